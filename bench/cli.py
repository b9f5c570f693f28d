"""Benchmark what a user waits for at the command line: the quickstart suite in a fresh
clone (no compiled kernel cached yet: what a newcomer's first run pays), the quickstart
from an empty results folder and cache with the kernels cached, a no-op rerun of it (every
episode stored), `harness report` (a forced rewrite of the report), and the start-up of
`harness list`. Prints its figures.

    .venv/bin/python bench/cli.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def seconds(*args: str, cwd: Path = ROOT) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "harness", *args], check=True, cwd=cwd, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def first_run_in_a_fresh_clone() -> float:
    """The quickstart in a clone of this repository's HEAD: its packages have no compiled
    kernel cached (numba caches beside the sources), as in a newcomer's fresh clone."""
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True)
        return seconds("run", "--results", str(Path(tmp) / "results"), "--quiet", cwd=clone)


def main() -> None:
    cold = first_run_in_a_fresh_clone()
    with tempfile.TemporaryDirectory() as tmp:
        suite = str(ROOT / "suites" / "quickstart.yaml")
        first = seconds("run", suite, "--results", tmp, "--quiet")
        reruns = [seconds("run", suite, "--results", tmp, "--quiet") for _ in range(3)]
        report = seconds("report", str(Path(tmp) / "quickstart"))
    listing = min(seconds("list") for _ in range(3))
    print(f"quickstart in a fresh clone (no compiled kernel cached): {cold:.1f} s")
    print(f"quickstart from an empty cache, kernels cached: {first:.1f} s")
    print(f"no-op rerun of the quickstart: {min(reruns):.2f} s (best of 3; {', '.join(f'{r:.2f}' for r in reruns)})")
    print(f"harness report (forced rewrite of tables, curves, snapshots): {report:.1f} s")
    print(f"harness list: {listing:.2f} s")


if __name__ == "__main__":
    main()
