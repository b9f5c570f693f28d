"""Benchmark plug-in policies under isolation: one run of the examples suite
(examples/suite.yaml: plug-in worlds, policies, a learner, a metric as a heuristic and as a
learner's feature) from an empty results folder on one worker, in the default isolation;
prints the run's own timing of its stages and each policy's mean seconds per episode, its
first episode apart (each worker's first starts its processes and loads what they share).

    .venv/bin/python bench/plugins.py [--workers 1]
"""

from __future__ import annotations

import argparse
import os
import re
import sqlite3
import statistics
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as results:
        done = subprocess.run([sys.executable, "-m", "harness", "run", str(ROOT / "examples" / "suite.yaml"), "--results",
                               results, "--workers", str(args.workers), "--quiet"], capture_output=True, text=True,
                              cwd=results, env=dict(os.environ, PYTHONPATH=str(ROOT)))
        if done.returncode != 0:
            sys.exit(done.stderr[-2000:])
        stages = re.search(r"run now \(([^)]*)\)", " ".join(done.stdout.split()))
        print(f"examples suite, {args.workers} worker(s): {stages.group(1) if stages else '?'}")
        rows = sqlite3.connect(Path(results) / "examples" / "episodes.sqlite").execute(
            "SELECT policy, wall_time FROM episodes ORDER BY dataset, world_index")
        times = defaultdict(list)
        for policy, seconds in rows:
            times[policy].append(seconds)
    print("seconds per episode (first episode; mean of the others):")
    for policy, values in sorted(times.items()):
        print(f"  {policy:24s} {values[0]:6.2f}  {statistics.mean(values[1:]):6.2f}  ({len(values)} episodes)")


if __name__ == "__main__":
    main()
