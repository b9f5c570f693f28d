"""Benchmark the paper-scale 2D suite (`suites/paper/fig3_2d.yaml`: T=30, |A|=300, 100
train / 100 test worlds on two datasets) from an empty results folder and
cache, and print the wall time of each stage (rendering, training per learner, episodes,
report).
Targets for that suite on 2 cores, its competitors and the clairvoyant oracle, each learner
trained once (`--seeds 1`): the whole of it in 8 minutes or less, its learners' training
alone in 4. Its belief-only reference column
(`oracle_hallucinating`, whose bank of 50 worlds is rendered at each test world's pose
graph: `bench/hallucinating.py` times it apart) is left out with `--without`. On several
workers the episodes of the untrained policies run while the learners train, so the training
stage of the whole suite holds them too; `--learners-only` runs the suite's learners alone
(no other policy, no belief-only reference, no compared pairs), whose training stage is
their training alone. Another
suite (say `suites/paper/spectrum_unc.yaml`) gets the same stages printed, without a target.
`--replicates-against-one 5` times the learners' training alone at one replicate and at 5
(the suite's `seeds` overridden); target: 5 replicates in at most 4 times one's wall time.

    .venv/bin/python bench/paper.py [suite.yaml] [--without POLICY ...] [--learners-only] [--seeds N] [--results FOLDER]
    .venv/bin/python bench/paper.py --learners-only --seeds 1
    .venv/bin/python bench/paper.py --replicates-against-one 5 --without oracle_hallucinating
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # before bench/, whose learners.py would shadow the package
TARGET_MINUTES = 8
TRAINING_TARGET_MINUTES = 4
DEFAULT_SUITE = ROOT / "suites" / "paper" / "fig3_2d.yaml"


def load(suite: Path, without: list[str], learners_only: bool = False, seeds: int | None = None):
    """The suite resolved as `harness run` would, less the policies named in `without`
    (with `learners_only`: its learners alone, and no compared pairs; with `seeds`: every
    competing learner trained that many times)."""
    from harness.reporting.styles import policy_kind
    from harness.spec.suite import Suite, load_suite, parse_yaml, resolve_suite

    if not without and not learners_only and seeds is None:
        return load_suite(suite)
    data = parse_yaml(suite.read_text(), str(suite))
    kept = [p for p in data["policies"] if p.get("name", p["id"]) not in without]
    if seeds is not None:
        kept = [dict(p, seeds=seeds) if policy_kind(p["id"]) == "learner" else p for p in kept]
    if without and len(kept) == len(data["policies"]):
        sys.exit(f"{suite}: no policy named {', '.join(without)}")
    if learners_only:
        # the learners that compete (a belief-only reference such as the hallucinating oracle
        # trains too, but is not one of them)
        kept = [p for p in kept if policy_kind(p["id"]) == "learner"]
        data["report"] = {k: v for k, v in (data.get("report") or {}).items() if k != "compare"}
    folder = str(suite.resolve().parent)
    return resolve_suite(Suite(**{**data, "policies": kept}), [folder], folder)


def main() -> None:
    from harness.pipeline import run

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suite", nargs="?", type=Path, default=DEFAULT_SUITE)
    parser.add_argument("--without", action="append", default=[], metavar="POLICY",
                        help="leave out the policy of this name (repeatable)")
    parser.add_argument("--learners-only", action="store_true",
                        help="run the suite's learners alone: its training stage is their training alone")
    parser.add_argument("--seeds", type=int, default=None, metavar="N",
                        help="train every competing learner N times (replicates; default: as the suite says)")
    parser.add_argument("--replicates-against-one", type=int, default=None, metavar="N",
                        help="time the learners alone at one replicate and at N, and print the ratio of their "
                             "training stages (target: at most 4 for N = 5)")
    parser.add_argument("--results", type=Path, default=None, metavar="FOLDER",
                        help="keep the results here (an empty or new folder; default: a temporary one)")
    args = parser.parse_args()
    if args.results is not None and args.results.exists() and any(args.results.iterdir()):
        sys.exit(f"--results: {args.results} is not empty (the suite is timed from an empty folder)")
    suite = args.suite
    if args.replicates_against_one:
        return replicates_against_one(suite, args.without, args.replicates_against_one)
    resolved = load(suite, args.without, args.learners_only, args.seeds)
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.results or Path(tmp)
        started = time.perf_counter()
        outcome = run(resolved, folder)
        total = time.perf_counter() - started
        manifest = json.loads((folder / resolved.suite.name / "manifest.json").read_text())
    report = total - sum(outcome.seconds.values())
    left_out = f" (without {', '.join(args.without)})" if args.without else ""
    left_out += " (its learners alone)" if args.learners_only else ""
    print(f"{suite.name}{left_out}: {outcome.planned} episodes, {outcome.rendered} worlds rendered, "
          f"{len(outcome.failures)} failures, {os.cpu_count()} cores")
    for stage, seconds in [*outcome.seconds.items(), ("report", report)]:
        print(f"  {stage:<10} {seconds / 60:6.1f} min")
        if stage == "training":
            for name, spent in sorted(outcome.training_seconds.items()):
                history = manifest.get("training", {}).get(name, {}).get("history", [])
                score = max((h["validation"] for h in history if "validation" in h), default=float("nan"))
                print(f"    {name:<40} {spent / 60:5.1f} min  (best validation {score:.3f})")
    if suite.resolve() != DEFAULT_SUITE.resolve() or args.seeds != 1:  # the targets are at one replicate
        print(f"  {'total':<10} {total / 60:6.1f} min")
        return
    # the training target is the learners' training alone (`--learners-only`); the whole
    # suite's training stage also holds the untrained policies' episodes
    training = outcome.seconds.get("training", 0.0)
    targets = [("training", training, TRAINING_TARGET_MINUTES)] if args.learners_only else \
        [("total", total, TARGET_MINUTES)]
    for what, seconds, target in targets:
        verdict = "met" if seconds <= target * 60 else "NOT met"
        print(f"  {what:<10} {seconds / 60:6.1f} min (target <= {target} min: {verdict})")


def replicates_against_one(suite: Path, without: list[str], n: int) -> None:
    """The learners' training alone at one replicate and at `n`, each from an empty folder."""
    from harness.pipeline import run

    seconds = {}
    for seeds in (1, n):
        with tempfile.TemporaryDirectory() as tmp:
            outcome = run(load(suite, without, True, seeds), Path(tmp))
            seconds[seeds] = outcome.seconds.get("training", 0.0)
            print(f"{suite.name}, its learners alone at {seeds} replicate(s): training {seconds[seeds] / 60:.1f} min "
                  f"({len(outcome.training_seconds)} models, {len(outcome.failures)} failures, {os.cpu_count()} cores)")
    ratio = seconds[n] / seconds[1]
    verdict = "met" if ratio <= 4 else "NOT met"
    print(f"  {n} replicates / 1: {ratio:.2f}x" + (f" (target <= 4 for 5 replicates: {verdict})" if n == 5 else ""))


if __name__ == "__main__":
    main()
