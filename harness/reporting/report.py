"""The report of a suite, from its stored episodes: `table.md/.csv/.tex`,
`curves_<dataset>.png`, `snapshots_<dataset>.png` and `manifest.json` in the suite's
results folder. Every file is written atomically."""

from __future__ import annotations

import json
from pathlib import Path

from ..config import ResolvedSuite
from ..files import atomic_write
from .figures import plot_curves, save_figure
from .manifest import manifest
from .snapshots import write_snapshots
from .tables import summary_table, table_csv, table_md, table_tex


def write_report(out_dir: Path, rows: list[dict], resolved: ResolvedSuite, units: list,
                 cache_dir: Path) -> list[dict]:
    """Write every report file into `out_dir` from the store's `rows` of the planned
    `units`; returns the summary records."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    spec = resolved.suite.report
    datasets = [d.name for d in resolved.datasets]
    policies = [p.label for p in resolved.policies]
    records = summary_table(rows, datasets, policies, spec.confidence, spec.ci, resolved.suite.seed)
    atomic_write(out_dir / "table.csv", table_csv(records))
    atomic_write(out_dir / "table.md", table_md(records, datasets, policies, spec.confidence))
    atomic_write(out_dir / "table.tex", table_tex(records, datasets, policies, spec.confidence))
    for dataset in datasets:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        plot_curves(rows, dataset, policies, spec.confidence, ax=ax)
        save_figure(fig, out_dir / f"curves_{dataset}.png")
        plt.close(fig)
    atomic_write(out_dir / "manifest.json",
                 json.dumps(manifest(resolved, units), indent=2, sort_keys=True, default=str) + "\n")
    write_snapshots(resolved, units, rows, out_dir, cache_dir)
    return records
