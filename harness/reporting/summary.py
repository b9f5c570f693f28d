"""The summary table a run prints at its end (rich), from the report's records."""

from __future__ import annotations

import sys


def print_summary(records, console, title="final cumulative reward on test worlds") -> None:
    from rich.table import Table

    from .tables import incomplete

    missing = incomplete(records)
    records = [r for r in records if r["n"]]  # a planned cell with no episode is only named above
    if missing:
        cells = ", ".join(f"{r['dataset']}/{r['policy']} ({r['n']}/{r['planned']})" for r in missing[:8])
        more = f" and {len(missing) - 8} more" if len(missing) > 8 else ""
        print(f"warning: the store holds fewer episodes than the suite plans; incomplete: {cells}{more}",
              file=sys.stderr)

    table = Table(title=title)
    for column in ("dataset", "policy", "n", "mean", "median", "95% CI"):
        table.add_column(column, justify="left" if column in ("dataset", "policy") else "right")
    best = {}
    for r in records:
        if r["dataset"] not in best or r["median"] > best[r["dataset"]]["median"]:
            best[r["dataset"]] = r
    for r in records:
        style = "bold" if best[r["dataset"]] is r else None
        table.add_row(r["dataset"], r["policy"], str(r["n"]), f"{r['mean']:.3f}", f"{r['median']:.3f}",
                      f"[{r['ci_lo']:.3f}, {r['ci_hi']:.3f}]", style=style)
    console.print(table)
