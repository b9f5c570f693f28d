"""What a small run costs whatever it does: the CPU seconds of a whole `harness run` of a
tiny suite (two datasets, five test worlds, a random and a clairvoyant policy), counted
over every process it starts (main, fork servers, pool workers, policy processes,
sandboxes), on 1 and on 2 workers. The tests run about a hundred such runs, so this fixed
cost is much of the test run's CPU. The processes are counted in a cgroup of their own
(cgroup v1 `cpuacct` or v2, as root); without one, from /proc/stat, which is right only
when nothing else runs.

    .venv/bin/python bench/runcost.py [--runs 3] [--tree PATH]

`--tree` runs another checkout's harness (its `harness` package first on the path), to
compare two commits on one machine in one sitting.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.testrun import busy_seconds  # noqa: E402
from tests.conftest import TINY_SUITE  # noqa: E402


def _cgroup() -> tuple[Path, str] | None:
    """A fresh cgroup to count in, and the file giving its CPU, or None."""
    for base, counter in ((Path("/sys/fs/cgroup/cpuacct"), "cpuacct.usage"), (Path("/sys/fs/cgroup"), "cpu.stat")):
        if (base / counter).exists() or (base / "cgroup.procs").exists():
            folder = base / f"infogather-bench-{os.getpid()}"
            try:
                folder.mkdir(exist_ok=True)
            except OSError:
                continue
            if (folder / counter).exists():
                return folder, counter
            folder.rmdir()
    return None


def _cgroup_seconds(group: tuple[Path, str]) -> float:
    folder, counter = group
    text = (folder / counter).read_text()
    if counter == "cpuacct.usage":
        return int(text) / 1e9
    usage = dict(line.split() for line in text.splitlines())
    return int(usage["usage_usec"]) / 1e6


def one_run(tree: Path, suite: Path, results: Path, workers: int, group) -> tuple[float, float]:
    """Wall and CPU seconds of one run of `suite` from scratch (its worlds rendered anew)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = [sys.executable, "-m", "harness", "run", str(suite), "--results", str(results), "--workers",
               str(workers), "--quiet"]
    if group is not None:
        command = ["sh", "-c", f'echo $$ > "{group[0] / "cgroup.procs"}" && exec "$@"', "sh", *command]
        before = _cgroup_seconds(group)
    else:
        before = busy_seconds()
    start = time.perf_counter()
    subprocess.run(command, cwd=tree, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    time.sleep(0.5)  # processes that outlive the main one by a moment (the fork server)
    after = _cgroup_seconds(group) if group is not None else busy_seconds()
    return wall, after - before


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--tree", type=Path, default=ROOT)
    args = parser.parse_args()
    group = _cgroup()
    print(f"CPU counted {'in a cgroup of its own' if group else 'from /proc/stat (valid only on a quiet machine)'}; "
          f"harness from {args.tree}")
    with tempfile.TemporaryDirectory() as folder:
        suite = Path(folder) / "tiny.yaml"
        suite.write_text(textwrap.dedent(TINY_SUITE))
        one_run(args.tree, suite, Path(folder) / "warm", 1, group)  # kernels and imports warm
        for workers in (1, 2):
            figures = [one_run(args.tree, suite, Path(folder) / f"r{workers}-{i}", workers, group)
                       for i in range(args.runs)]
            print(f"  {workers} worker{'s' if workers > 1 else ''}: wall {statistics.median(f[0] for f in figures):.2f} s, "
                  f"CPU {statistics.median(f[1] for f in figures):.2f} s (median of {args.runs}; "
                  f"CPU {min(f[1] for f in figures):.2f}-{max(f[1] for f in figures):.2f})")
    if group is not None:
        group[0].rmdir()


if __name__ == "__main__":
    main()
