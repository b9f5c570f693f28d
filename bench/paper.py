"""Benchmark the paper-scale 2D suite (`suites/paper/fig3_2d.yaml`: T=30, |A|=300, 100
train / 100 test worlds on two datasets, 11 policies) from an empty results folder and
cache, and print the wall time of each stage (rendering, training per learner, episodes,
report).
Target: the whole suite in 20 minutes or less on 2 cores.

    .venv/bin/python bench/paper.py [suite.yaml]
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # before bench/, whose learners.py would shadow the package
TARGET_MINUTES = 20


def main() -> None:
    from harness.pipeline import run
    from harness.suite import load_suite

    suite = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "suites" / "paper" / "fig3_2d.yaml"
    resolved = load_suite(suite)
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        outcome = run(resolved, Path(tmp))
        total = time.perf_counter() - started
        manifest = json.loads((Path(tmp) / resolved.suite.name / "manifest.json").read_text())
    report = total - sum(outcome.seconds.values())
    print(f"{suite.name}: {outcome.planned} episodes, {outcome.rendered} worlds rendered, "
          f"{len(outcome.failures)} failures, {os.cpu_count()} cores")
    for stage, seconds in [*outcome.seconds.items(), ("report", report)]:
        print(f"  {stage:<10} {seconds / 60:6.1f} min")
        if stage == "training":
            for name, spent in sorted(outcome.training_seconds.items()):
                history = manifest.get("training", {}).get(name, {}).get("history", [])
                score = max((h["validation"] for h in history if "validation" in h), default=float("nan"))
                print(f"    {name:<40} {spent / 60:5.1f} min  (best validation {score:.3f})")
    verdict = "met" if total <= TARGET_MINUTES * 60 else "NOT met"
    print(f"  {'total':<10} {total / 60:6.1f} min (target <= {TARGET_MINUTES} min: {verdict})")


if __name__ == "__main__":
    main()
