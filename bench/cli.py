"""Benchmark what a user waits for at the command line. In a fresh clone of this
repository's HEAD with its own set-up (`scripts/setup.sh`: a new venv from the machine's
package cache, and the kernels compiled as its last step): the set-up, the first
quickstart after it, and the quickstart with the compiled-kernel cache emptied (what a
first run pays where the set-up's warm-up did not run) and the warm-up alone. Here: the
quickstart from an empty results folder and cache with the kernels cached, a no-op rerun
of it (every episode stored), `harness report` (a forced rewrite of the report), a run's
report drawn in one process and with its figures on 2 workers, and the start-up of
`harness list`. Prints its figures.

    .venv/bin/python bench/cli.py [--no-clone]
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def seconds(*args: str, cwd: Path = ROOT, python: str = sys.executable) -> float:
    start = time.perf_counter()
    subprocess.run([python, "-m", "harness", *args], check=True, cwd=cwd, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def timed(command: list[str], cwd: Path) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, cwd=cwd, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def empty_kernel_cache(clone: Path) -> None:
    """Remove numba's compiled kernels (index and data files beside the sources)."""
    for path in clone.rglob("__pycache__/*.nb[ic]"):
        path.unlink()


def fresh_clone() -> list[str]:
    """The newcomer's path in a clone of HEAD, with its own venv."""
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True)
        setup = timed(["bash", "scripts/setup.sh"], clone)
        python = str(clone / ".venv" / "bin" / "python")
        first = seconds("run", "--results", str(Path(tmp) / "r1"), "--quiet", cwd=clone, python=python)
        empty_kernel_cache(clone)
        cold = seconds("run", "--results", str(Path(tmp) / "r2"), "--quiet", cwd=clone, python=python)
        empty_kernel_cache(clone)
        warm = timed([python, "-m", "harness.warmup"], clone)
    return [f"fresh clone: scripts/setup.sh (new venv from the package cache, kernels compiled) {setup:.1f} s",
            f"fresh clone: first quickstart after set-up {first:.1f} s (set-up plus first run {setup + first:.1f} s)",
            f"fresh clone: quickstart with the kernel cache emptied {cold:.1f} s",
            f"fresh clone: the set-up's warm-up alone, kernel cache emptied {warm:.1f} s"]


def report_in_run(suite: str, results: Path) -> tuple[float, float]:
    """A run's forced report of the quickstart's store: drawn in one process, and with its
    figures on 2 workers (started before the clock, as a run's are)."""
    sys.path.insert(0, str(ROOT))
    from harness.pipeline import default_cache, report
    from harness.running.context import RunContext
    from harness.running.executors import LocalExecutor
    from harness.running.planning import make_plan
    from harness.running.store import Store
    from harness.spec.suite import load_suite

    resolved = load_suite(suite)
    plan, store = make_plan(resolved), Store(results / "quickstart", "quickstart", create=False)
    cache = default_cache(results)
    try:
        start = time.perf_counter()
        run = RunContext(resolved, results / "quickstart", cache, store=store, plan=plan)
        report(run)
        one = time.perf_counter() - start
        with LocalExecutor(2) as executor:
            start = time.perf_counter()
            report(dataclasses.replace(run, executor=executor))
            two = time.perf_counter() - start
    finally:
        store.close()
    return one, two


def main() -> None:
    clone_lines = [] if "--no-clone" in sys.argv else fresh_clone()
    with tempfile.TemporaryDirectory() as tmp:
        suite = str(ROOT / "suites" / "quickstart.yaml")
        first = seconds("run", suite, "--results", tmp, "--quiet")
        reruns = [seconds("run", suite, "--results", tmp, "--quiet") for _ in range(3)]
        report = seconds("report", str(Path(tmp) / "quickstart"))
        alone, pooled = report_in_run(suite, Path(tmp))
    listing = min(seconds("list") for _ in range(3))
    for line in clone_lines:
        print(line)
    print(f"quickstart from an empty cache, kernels cached: {first:.1f} s")
    print(f"no-op rerun of the quickstart: {min(reruns):.2f} s (best of 3; {', '.join(f'{r:.2f}' for r in reruns)})")
    print(f"harness report (forced rewrite of tables, curves, snapshots): {report:.1f} s")
    print(f"a run's report (forced): in one process {alone:.1f} s, its figures on 2 workers {pooled:.1f} s")
    print(f"harness list: {listing:.2f} s")


if __name__ == "__main__":
    main()
