"""The learner ladder's outcome, from its results folder alone (validation scores only):
per learner, each rung's validation score on each dataset (its best iteration's mean final
reward on the 40 validation worlds), their mean, the training diagnostics at that
iteration, and the rung the suite's selection rule picks. Writes LADDER.md.

    .venv/bin/python scripts/ladder.py results/paper_learner_ladder docs/results/paper/learner_ladder/LADDER.md [COMMIT]

COMMIT names the code the run started from (default: the manifest's git revision).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

TIE = 0.002  # a later rung must beat an earlier one by more than this (suites/paper/learner_ladder.yaml)


def records(folder: Path) -> dict:
    """{learner prefix: {rung: {dataset: (score, diagnostics at the best iteration)}}}."""
    manifest = json.loads((folder / "manifest.json").read_text())
    out = {}
    for name, record in manifest["training"].items():
        rung, dataset = name.split("@")
        history = record["history"]
        best = history[record["best_iteration"] - 1]
        stored = json.loads((folder / "models" / f"{record['model']}.json").read_text())
        diagnostics = {"spearman": best.get("spearman"), "regret": best.get("regret"),
                       "travel_half": best.get("travel_half"),
                       "oracle_travel_half": stored.get("diagnostics", {}).get("oracle_travel_half"),
                       "state_share": stored.get("diagnostics", {}).get("state_share"),
                       "states": best.get("states"), "rows": best.get("rows")}
        out.setdefault(rung.split("_", 1)[0], {}).setdefault(rung, {})[dataset] = (best["validation"], diagnostics)
    return out


def choose(rungs: dict) -> str:
    """The suite's rule: the best mean validation score; later rungs must win by > TIE."""
    chosen, best = None, None
    for rung, by_dataset in rungs.items():  # in the suite's order
        mean = sum(s for s, _ in by_dataset.values()) / len(by_dataset)
        if best is None or mean > best + TIE:
            chosen, best = rung, mean
    return chosen


def figure(value, digits: int = 3) -> str:
    return "-" if value is None or value != value else f"{value:.{digits}f}"


def markdown(folder: Path, commit: str) -> str:
    learners = records(folder)
    names = {"q": "qval_agg (Hidden-Con)", "r": "reward_agg (Hidden-Unc)"}
    lines = ["# The learner ladder: validation scores", "",
             f"From `{folder}` (suites/paper/learner_ladder.yaml, the code of commit {commit}). Each cell: the rung's",
             "validation score on the dataset (its best iteration's mean final reward on the last quarter",
             "of the 160 train worlds, 40 validation worlds); no test world was read. Selection rule",
             f"(fixed in the suite file before it ran): the best mean, a later rung winning only by more than {TIE}.",
             ""]
    for prefix, rungs in learners.items():
        datasets = list(next(iter(rungs.values())))
        chosen = choose(rungs)
        lines += [f"## {names.get(prefix, prefix)}", "",
                  "| rung | " + " | ".join(datasets) + " | mean |", "|---" * (len(datasets) + 2) + "|"]
        for rung, by_dataset in rungs.items():
            mean = sum(s for s, _ in by_dataset.values()) / len(by_dataset)
            cells = " | ".join(figure(by_dataset[d][0]) for d in datasets)
            mark = "**" if rung == chosen else ""
            lines.append(f"| {mark}{rung}{mark} | {cells} | {mark}{mean:.3f}{mark} |")
        lines += ["", f"Chosen: **{chosen}**.", "",
                  "Diagnostics at each rung's best iteration (validation states labelled with every feasible "
                  "action): within-state Spearman / regret / travel by T/2 (the oracle's in brackets):", "",
                  "| rung | " + " | ".join(datasets) + " |", "|---" * (len(datasets) + 1) + "|"]
        for rung, by_dataset in rungs.items():
            cells = []
            for d in datasets:
                g = by_dataset[d][1]
                cells.append(f"{figure(g['spearman'], 2)} / {figure(g['regret'])} / {figure(g['travel_half'], 1)} "
                             f"({figure(g['oracle_travel_half'], 1)})")
            lines.append(f"| {rung} | " + " | ".join(cells) + " |")
        shares = " ".join(f"{d} {figure(next(iter(rungs.values()))[d][1]['state_share'], 2)};" for d in datasets)
        lines += ["", f"Share of the label variance between states (absolute labels): {shares}", ""]
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    folder, out = Path(sys.argv[1]), Path(sys.argv[2])
    commit = sys.argv[3] if len(sys.argv) > 3 else \
        (json.loads((folder / "manifest.json").read_text()).get("git_revision") or "unknown")[:7]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(markdown(folder, commit))
    print(out.read_text())
