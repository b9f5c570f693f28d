"""The gap table of `compare.md`: where a belief-only reference (the hallucinating oracle)
ran, the clairvoyant oracle's lead over the learner split into the information the robot
does not have and what the learner's features do not express, from the comparison
records of `harness.reporting.compare`."""

from __future__ import annotations

import numpy as np

LEARNER_VS = "learner vs heuristic"
INFORMATION = "information gap (clairvoyant - hallucinating)"
FEATURES = "feature gap (hallucinating - best learner)"


def gaps(records) -> list[dict]:
    """Per dataset with a belief-only reference: the clairvoyant oracle's lead over the best
    learner split into information (oracle - reference) and features (reference - learner),
    with the learner's lead over the heuristic it leads least; `information_share` is the first
    part's share of the whole (NaN unless both parts are positive: a reference below the
    learner splits nothing)."""
    out = []
    for dataset in dict.fromkeys(r["dataset"] for r in records):
        mine = {r["what"]: r for r in records if r["dataset"] == dataset and r["n"]}
        if INFORMATION not in mine or FEATURES not in mine:
            continue
        info, feat = mine[INFORMATION], mine[FEATURES]
        whole = info["mean"] + feat["mean"]
        out.append({"dataset": dataset, "information": info, "features": feat,
                    "learner": strongest_heuristic(records, dataset),
                    "information_share": (info["mean"] / whole if min(info["mean"], feat["mean"]) > 0
                                          else float("nan"))})
    return out


def strongest_heuristic(records, dataset: str) -> dict | None:
    """The chosen learner's comparison with the heuristic it leads least (or trails most)."""
    rows = [r for r in records if r["dataset"] == dataset and r["what"] == LEARNER_VS and r["n"]]
    return min(rows, key=lambda r: r["mean"]) if rows else None


def gap_md(records) -> str:
    """The gap table (markdown), or "" where no belief-only reference ran."""
    rows = gaps(records)
    if not rows:
        return ""
    cell = lambda r: f"{r['mean']:+.3f} [{r['ci_lo']:+.3f}, {r['ci_hi']:+.3f}]" if r else "-"  # noqa: E731
    lines = ["Where the clairvoyant oracle's lead over the learner comes from (the learner of best validation "
             "score; paired by test world, mean [CI]): the information the robot does not have (clairvoyant - "
             "hallucinating) and what the learner's features do not express (hallucinating - learner); share: "
             "the information part of the sum.", "",
             "| dataset | clairvoyant - hallucinating | hallucinating - learner | learner - strongest heuristic "
             "| information share |", "|---|---|---|---|---|"]
    for g in rows:
        share = "-" if not np.isfinite(g["information_share"]) else f"{g['information_share']:.0%}"
        lines.append(f"| {g['dataset']} | {cell(g['information'])} | {cell(g['features'])} | {cell(g['learner'])} "
                     f"| {share} |")
    return "\n".join(lines) + "\n"
