"""How fast this machine runs a fixed piece of single-threaded work right now: the
median seconds of five passes of a Python loop and a numpy sort (after one warm-up
pass). A VM's speed can move between hours, and between runs a minute apart, with the
same code: run this a few times around a timed run (a test run, a bench) to tell the
code's changes from the machine's; two timings compare only at like reference speeds.
Right only when nothing else runs.

    .venv/bin/python bench/speed.py [--runs 6]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def _work() -> None:
    total = 0
    for i in range(1_500_000):
        total += i * i % 7
    np.sort(np.random.default_rng(0).random(1_000_000))


def reference_seconds(repeats: int = 5) -> float:
    """The median seconds of `repeats` passes of the fixed work (one warm-up pass first)."""
    _work()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        _work()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=6, help="medians to take, one after the other")
    args = parser.parse_args()
    medians = [reference_seconds() for _ in range(args.runs)]
    print("reference work, seconds (median of 5 passes each; lower is faster): "
          + ", ".join(f"{m:.3f}" for m in medians))
    print(f"spread: {min(medians):.3f}-{max(medians):.3f} s ({100 * (max(medians) / min(medians) - 1):.0f}%)")


if __name__ == "__main__":
    main()
