"""The learner ladder's outcome, from its results folders alone (validation scores only):
per learner, each rung's validation score on each dataset (its best iteration's mean final
reward on the 40 validation worlds) over its replicates (training seeds), their mean, the
gain over the package default when the suite ran, with a 95% Welch interval across the replicates, the
training diagnostics at the best iteration, and the rung the suite's selection rule picks.
Writes LADDER.md. One results folder per ladder suite (suites/paper/learner_ladder_q.yaml and
learner_ladder_r.yaml, one learner each), in any order:

    .venv/bin/python scripts/ladder.py results/paper_learner_ladder_q results/paper_learner_ladder_r \
        -o docs/results/paper/learner_ladder/LADDER.md

Each folder's section names the commit its run started from (its manifest's git revision).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

CLOSE = 0.002  # a rung whose mean gain exceeds this but whose interval holds 0 is close (the suite's rule)
DEFAULTS = {"q": "q_4_rank", "r": "r_1_labels"}  # the package defaults when the ladder suites ran: their rule
# measures every rung against these


def records(folder: Path) -> dict:
    """{learner prefix: {rung: {dataset: [(score, diagnostics at the best iteration) per
    replicate, in replicate order]}}}."""
    manifest = json.loads((folder / "manifest.json").read_text())
    out = {}
    for name, record in manifest["training"].items():
        rung, rest = name.split("@")
        dataset, _, replicate = rest.partition("#")
        history = record["history"]
        best = history[record["best_iteration"] - 1]
        stored = json.loads((folder / "models" / f"{record['model']}.json").read_text())
        diagnostics = {"spearman": best.get("spearman"), "regret": best.get("regret"),
                       "travel_half": best.get("travel_half"),
                       "oracle_travel_half": stored.get("diagnostics", {}).get("oracle_travel_half"),
                       "state_share": stored.get("diagnostics", {}).get("state_share"),
                       "states": best.get("states"), "rows": best.get("rows")}
        cell = out.setdefault(rung.split("_", 1)[0], {}).setdefault(rung, {}).setdefault(dataset, {})
        cell[int(replicate or 0)] = (best["validation"], diagnostics)
    return {prefix: {rung: {d: [cell[k] for k in sorted(cell)] for d, cell in by.items()}
                     for rung, by in rungs.items()} for prefix, rungs in out.items()}


def replicate_scores(by_dataset: dict) -> np.ndarray:
    """A rung's score on each replicate: its validation scores averaged over the datasets."""
    n = min(len(v) for v in by_dataset.values())
    return np.array([np.mean([by_dataset[d][k][0] for d in by_dataset]) for k in range(n)])


def welch(a: np.ndarray, b: np.ndarray, confidence: float = 0.95) -> tuple[float, float, float]:
    """mean(a) - mean(b) and its Welch interval (unequal variances, Welch-Satterthwaite df)."""
    from scipy.stats import t

    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    gap = float(a.mean() - b.mean())
    if va + vb == 0:
        return gap, gap, gap
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    half = float(t.ppf(0.5 + confidence / 2, df) * np.sqrt(va + vb))
    return gap, gap - half, gap + half


def gains(rungs: dict, default: str) -> dict:
    """{rung: (gain, lo, hi)} over the default, across replicates."""
    base = replicate_scores(rungs[default])
    return {rung: welch(replicate_scores(by), base) for rung, by in rungs.items() if rung != default}


def choose(rungs: dict, default: str) -> tuple[str, list[str]]:
    """The suite's rule: the default changes only to a rung whose gain interval excludes 0
    above it (the highest mean gain among several); and the close rungs (mean gain above
    CLOSE, interval holding 0), which get 5 seeds before the rule is applied again."""
    measured = gains(rungs, default)
    winners = {rung: g for rung, g in measured.items() if g[1] > 0}
    close = [rung for rung, (gain, lo, _) in measured.items() if gain > CLOSE and lo <= 0]
    return (max(winners, key=lambda r: winners[r][0]) if winners else default), close


def figure(value, digits: int = 3) -> str:
    return "-" if value is None or value != value else f"{value:.{digits}f}"


def revision(folder: Path) -> str:
    return (json.loads((folder / "manifest.json").read_text()).get("git_revision") or "unknown")[:7]


def markdown(folders: list[Path]) -> str:
    learners, sources = {}, {}
    for folder in folders:
        for prefix, rungs in records(folder).items():
            learners[prefix], sources[prefix] = rungs, folder
    names = {"q": "qval_agg (Hidden-Con)", "r": "reward_agg (Hidden-Unc)"}
    lines = ["# The learner ladder: validation scores", "",
             "Each learner's section names its results folder and suite. Each cell: the rung's",
             "validation score on the dataset (its best iteration's mean final reward on the last quarter",
             "of the 160 train worlds, 40 validation worlds), the mean over its replicates (training seeds) with",
             "the least and greatest replicate in brackets; no test world's score enters it. Gain: over the package default when the suite ran,",
             "of the replicates' means over the datasets, with a 95% Welch interval across the replicates.",
             "Selection rule (fixed in the suite file before it ran): the default changes only to a rung whose",
             "gain interval excludes 0 above it; a rung whose mean gain exceeds "
             f"{CLOSE} with an interval holding 0 is close (5 seeds, then the rule again).", ""]
    for prefix, rungs in learners.items():
        datasets = list(next(iter(rungs.values())))
        default = DEFAULTS[prefix]
        chosen, close = choose(rungs, default)
        measured = gains(rungs, default)
        lines += [f"## {names.get(prefix, prefix)}", "",
                  f"From `{sources[prefix]}` (suites/paper/learner_ladder_{prefix}.yaml, the code of commit "
                  f"{revision(sources[prefix])}).", "",
                  "| rung | seeds | " + " | ".join(datasets) + " | mean | gain over the default |",
                  "|---" * (len(datasets) + 4) + "|"]
        for rung, by_dataset in rungs.items():
            cells = []
            for d in datasets:
                scores = [s for s, _ in by_dataset[d]]
                spread = f" ({min(scores):.3f}-{max(scores):.3f})" if len(scores) > 1 else ""
                cells.append(f"{np.mean(scores):.3f}{spread}")
            per = replicate_scores(by_dataset)
            gain = "(the default)" if rung == default else "{:+.3f} [{:+.3f}, {:+.3f}]".format(*measured[rung])
            mark = "**" if rung == chosen else ""
            lines.append(f"| {mark}{rung}{mark} | {len(per)} | " + " | ".join(cells) +
                         f" | {mark}{per.mean():.3f}{mark} | {gain} |")
        outcome = (f"the default **{default}** stays" if chosen == default else f"the default changes to **{chosen}**")
        lines += ["", f"Outcome: {outcome}" + (f"; close: {', '.join(close)}." if close else "."), "",
                  "Diagnostics at each rung's best iteration, the mean over its replicates (validation states "
                  "labelled with every feasible action): within-state Spearman / regret / travel by T/2 (the "
                  "oracle's in brackets):", "",
                  "| rung | " + " | ".join(datasets) + " |", "|---" * (len(datasets) + 1) + "|"]
        for rung, by_dataset in rungs.items():
            cells = []
            for d in datasets:
                mean = lambda key: float(np.nanmean([np.nan if g[key] is None else g[key]  # noqa: E731
                                                     for _, g in by_dataset[d]]))
                cells.append(f"{figure(mean('spearman'), 2)} / {figure(mean('regret'))} / "
                             f"{figure(mean('travel_half'), 1)} ({figure(mean('oracle_travel_half'), 1)})")
            lines.append(f"| {rung} | " + " | ".join(cells) + " |")
        first = next(iter(rungs.values()))
        shares = " ".join(f"{d} {figure(first[d][0][1]['state_share'], 2)};" for d in datasets)
        lines += ["", f"Share of the label variance between states (absolute labels): {shares}", ""]
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="The learner ladder's LADDER.md from its results folders.")
    parser.add_argument("folders", nargs="+", type=Path, metavar="RESULTS_DIR")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args()
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(markdown(args.folders))
    print(args.output.read_text())
