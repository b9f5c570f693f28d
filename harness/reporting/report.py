"""The report of a suite, from its stored episodes: `scores.csv`, `table.md/.csv/.tex`,
`curves_<dataset>.png`, `differences_<dataset>.png`, `scores_<dataset>.png`,
`snapshots_<dataset>.png`, `report.html` and `manifest.json` in the suite's results
folder. Every policy has one style in all of them (`styles`). Every file is written atomically. The manifest carries a content hash of
everything the report is made from (rows, configuration, versions, revision): a report
whose hash is unchanged and whose files are all there is not written again."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..running.context import RunContext
from ..spec.config import ResolvedSuite, stable_hash
from ..files import atomic_write
from ..seeding import derive_seed
from .compare import compare_csv, compare_md, compare_tex, comparisons, headroom, leads
from .figures import figure_png, plot_curves, plot_differences, plot_scores, plot_travel, reference_policy
from .html import render_html, visible_shares
from .manifest import manifest, stored_trainings, validation_scores
from .scores import score_matrix, scores_csv
from .snapshots import snapshot_job, snapshot_png
from .styles import policy_styles
from .tables import summary_table, table_csv, table_md, table_tex
from .verdicts import aggregate_csv, aggregate_md, aggregate_tex, save_plots, verdicts


def report_files(resolved: ResolvedSuite) -> list[str]:
    """The files a report of `resolved` consists of (snapshots where enabled)."""
    names = ["scores.csv", "table.csv", "table.md", "table.tex", "compare.csv", "compare.md", "compare.tex",
             "aggregate.csv", "aggregate.md", "aggregate.tex", "aggregate_profiles.png", "aggregate_iqm.png",
             "aggregate_improvement.png", "report.html", "manifest.json"]
    for dataset in resolved.datasets:
        names += [f"curves_{dataset.name}.png", f"differences_{dataset.name}.png", f"scores_{dataset.name}.png"]
        if dataset.problem.budget is not None:
            names.append(f"travel_{dataset.name}.png")
        if resolved.suite.report.snapshots != []:
            names.append(f"snapshots_{dataset.name}.png")
    return names


def _written_hash(out_dir: Path) -> str | None:
    try:
        return json.loads((Path(out_dir) / "manifest.json").read_text()).get("report_hash")
    except (OSError, ValueError, AttributeError):
        return None


def with_travel(rows: list[dict], resolved: ResolvedSuite, cache_dir: Path) -> list[dict]:
    """`rows`, where a budgeted dataset's test episode was stored without its metres after
    each step (a store from before they were kept), with them computed from its nodes and
    its world's node positions in the cache (rows whose world is not cached stay as they are)."""
    import numpy as np

    from ..sensing.posegraph import distance_matrix, travelled

    budgeted = {d.name for d in resolved.datasets if d.problem.budget is not None}
    distances, out = {}, []
    for row in rows:
        if row.get("travelled") or row["dataset"] not in budgeted or row["split"] != "test":
            out.append(row)
            continue
        key = row["instance_key"]
        if key not in distances:
            try:
                distances[key] = distance_matrix(np.load(Path(cache_dir) / key / "positions.npy"))
            except (OSError, ValueError):
                distances[key] = None
        if distances[key] is None:
            out.append(row)
            continue
        out.append(dict(row, travelled=travelled(distances[key], row["nodes"], len(row["cumulative"]))))
    return out


def dataset_figures(dataset: str, scores, policies, styles: dict, confidence: float,
                    snapshot: tuple | None = None, budget: float | None = None) -> tuple[str, list]:
    """One dataset's figures as (file name, PNG bytes, caption): its curves, the paired
    differences to its reference, its scores and, with a travel `budget`, its reward
    against travel; or (with `snapshot`, `snapshot_job`'s arguments) its snapshots alone.
    Runs wherever the report's `map` sends it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if snapshot is not None:
        return dataset, [(f"snapshots_{dataset}.png", snapshot_png(*snapshot, styles),
                          "what each policy covered on test world 0")]
    drawn = []

    def keep(fig, name: str, caption: str) -> None:
        drawn.append((name, figure_png(fig), caption))
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.6, 4.2))
    plot_curves(scores, dataset, policies, styles, confidence, ax=ax)
    keep(fig, f"curves_{dataset}.png", "cumulative reward per step, mean and CI band")
    reference = reference_policy(scores, dataset, policies, styles)
    if reference is not None:
        ax = plot_differences(scores, dataset, policies, styles, reference, confidence)
        keep(ax.figure, f"differences_{dataset}.png", f"paired difference to {reference}")
    ax = plot_scores(scores, dataset, policies, styles)
    keep(ax.figure, f"scores_{dataset}.png", "final reward per test world")
    if budget is not None:
        ax = plot_travel(scores, dataset, policies, styles, budget)
        keep(ax.figure, f"travel_{dataset}.png", "cumulative reward against metres travelled")
    return dataset, drawn


def figure_jobs(resolved: ResolvedSuite, scores, policies, styles: dict, plan, by_unit: dict,
                cache_dir: Path) -> list[tuple]:
    """`dataset_figures`' argument tuples: each dataset's snapshots (the longest to draw,
    3D ones first) apart from its other figures, so that workers drawing them finish
    together."""
    spec = resolved.suite.report
    snapshots, others = [], []
    for d_index, dataset in enumerate(resolved.datasets):
        subset = scores.subset(dataset.name)
        others.append((dataset.name, subset, policies, styles, spec.confidence, None, dataset.problem.budget))
        job = snapshot_job(resolved, d_index, plan.units, by_unit, cache_dir)
        if job is not None:
            snapshots.append((-dataset.dimension, d_index, (dataset.name, None, (), styles, spec.confidence, job)))
    return [job for *_, job in sorted(snapshots, key=lambda s: s[:2])] + others


def write_report(run: RunContext, rows: list[dict], force: bool = True, strict: bool = True, run_revisions=None,
                 map=None, workers=None) -> list[dict]:
    """Write every report file into the run's results folder from the store's `rows` of
    its plan's units (unless `force` is off and the report on disk was made from the same
    content); returns the summary records (and, with n = 0, the planned cells that have no
    stored episode). `map(fn, argument tuples)` yields `fn(*args)` for each (an executor's
    `run`; default: one after the other here). `workers`: the cluster's worker records
    (`dask_executor.worker_record`, by address) for the manifest's isolation record."""
    out_dir, resolved, plan, cache_dir = Path(run.out_dir), run.resolved, run.plan, run.cache_dir
    rows = with_travel(rows, resolved, cache_dir)
    spec = resolved.suite.report
    datasets = [d.name for d in resolved.datasets]
    policies = [p.label for p in resolved.policies]
    scores = score_matrix(rows, spec.measure)  # read by the tables, the comparisons and the figures alike
    records = summary_table(scores, datasets, policies, spec.confidence, spec.ci, resolved.suite.seed, spec.measure)
    planned = {d.name: d.test for d in resolved.datasets}
    visible = visible_shares(rows)
    records = [dict(r, planned=planned[r["dataset"]], visible_share=visible.get(r["dataset"], float("nan")))
               for r in records]
    have = {(r["dataset"], r["policy"]) for r in records}
    # planned cells without one stored episode: no table cell, but `incomplete` names them
    absent = [{"dataset": d, "policy": p.label, "n": 0, "planned": planned[d]} for d in datasets
              for p in resolved.policies if p.runs_on(d) and (d, p.label) not in have]
    contents = manifest(resolved, plan, out_dir, run_revisions, workers)
    contents["report_hash"] = stable_hash({"manifest": contents, "rows": rows}, length=32)
    if not force and _written_hash(out_dir) == contents["report_hash"] and \
            all((out_dir / name).exists() for name in report_files(resolved)):
        return records + absent
    import matplotlib

    matplotlib.use("Agg")
    styles = policy_styles([(p.label, p.id) for p in resolved.policies])
    # each dataset's figures are drawn apart: on the run's workers (while the tables are
    # written here) where `map` is theirs, else here after the tables
    jobs = figure_jobs(resolved, scores, policies, styles, plan, {r["unit_id"]: r for r in rows}, cache_dir)
    drawing = None
    if map is not None:
        waiter = ThreadPoolExecutor(1)
        drawing = waiter.submit(lambda: list(map(dataset_figures, jobs)))
        waiter.shutdown(wait=False)
    reference = {p: styles[p].what for p in policies if not styles[p].competes}  # label: what it is
    ordered = [p for p in policies if p not in reference] + [p for p in policies if p in reference]
    trained = stored_trainings(resolved, plan, out_dir)
    compared = comparisons(scores, datasets, styles, [tuple(pair) for pair in spec.compare], spec.confidence, spec.ci,
                           resolved.suite.seed, absent={d: {p.label for p in resolved.policies if not p.runs_on(d)}
                                                        for d in datasets}, strict=strict, measure=spec.measure,
                           validation=validation_scores(trained))
    room = headroom(compared) if reference and any(styles[p].floor for p in policies) else None
    atomic_write(out_dir / "scores.csv", scores_csv(scores))
    atomic_write(out_dir / "table.csv", table_csv(records))
    lead = leads(scores, records, datasets, reference, spec.confidence, spec.ci, resolved.suite.seed, spec.measure)
    atomic_write(out_dir / "table.md", table_md(records, datasets, ordered, spec.confidence, reference, room,
                                                spec.measure, lead))
    atomic_write(out_dir / "table.tex", table_tex(records, datasets, ordered, spec.confidence, reference, room,
                                                  spec.measure, lead))
    atomic_write(out_dir / "compare.csv", compare_csv(compared))
    atomic_write(out_dir / "compare.md", compare_md(compared, spec.confidence, spec.measure))
    atomic_write(out_dir / "compare.tex", compare_tex(compared, spec.confidence))
    across = verdicts([dict(r, stratum=r["dataset"]) for r in rows],
                      [(d.name, d.name, d.problem.kind) for d in resolved.datasets], spec.confidence,
                      derive_seed(resolved.suite.seed, "aggregate"), spec.measure)
    atomic_write(out_dir / "aggregate.csv", aggregate_csv(across))
    atomic_write(out_dir / "aggregate.md", aggregate_md(across))
    atomic_write(out_dir / "aggregate.tex", aggregate_tex(across))
    save_plots(across, out_dir, styles)
    def place(done) -> tuple:  # each dataset's figures, then its snapshots, in the suite's order
        dataset, drawn = done
        return datasets.index(dataset), any(name.startswith("snapshots_") for name, *_ in drawn)

    figures = {dataset: [] for dataset in datasets}
    for dataset, drawn in sorted(drawing.result() if drawing else (dataset_figures(*job) for job in jobs), key=place):
        for name, png, _ in drawn:
            atomic_write(out_dir / name, png)
        figures[dataset] += [(name, caption) for name, _, caption in drawn]
    atomic_write(out_dir / "report.html",
                 render_html(resolved, records, rows, styles, figures, contents["git_revision"], out_dir, compared,
                             across, trained, lead))
    # last: a report interrupted before this point is written again on the next run
    atomic_write(out_dir / "manifest.json", json.dumps(contents, indent=2, sort_keys=True, default=str) + "\n")
    return records + absent
