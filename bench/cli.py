"""Benchmark what a user waits for at the command line: the quickstart suite from an
empty results folder and cache, a no-op rerun of it (every episode stored), `harness
report` (a forced rewrite of the report), and the start-up of `harness list`. Prints its
figures.

    .venv/bin/python bench/cli.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def seconds(*args: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "harness", *args], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        suite = str(ROOT / "suites" / "quickstart.yaml")
        first = seconds("run", suite, "--results", tmp, "--quiet")
        reruns = [seconds("run", suite, "--results", tmp, "--quiet") for _ in range(3)]
        report = seconds("report", str(Path(tmp) / "quickstart"))
    listing = min(seconds("list") for _ in range(3))
    print(f"quickstart from an empty cache: {first:.1f} s")
    print(f"no-op rerun of the quickstart: {min(reruns):.2f} s (best of 3; {', '.join(f'{r:.2f}' for r in reruns)})")
    print(f"harness report (forced rewrite of tables, curves, snapshots): {report:.1f} s")
    print(f"harness list: {listing:.2f} s")


if __name__ == "__main__":
    main()
