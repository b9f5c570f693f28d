"""Where the test run's time goes: runs the README's test command (or the pytest arguments
given) with a plug-in that records, for every test, its wall time and the CPU time of the
test process and of the children it reaped (subprocesses, pool workers, bubblewrap and
what it waited for; not grandchildren nobody waits for, such as a run's pool workers,
children of its fork server, whose CPU lands on whichever test stops that server), then
prints the totals, the files by CPU and the tests that wait most (wall minus CPU), and
the machine's busy CPU over the whole run (/proc/stat: every process, right only when
nothing else runs). That total is what two cores must share: half of it is the least
wall time the run can take.

    .venv/bin/python bench/testrun.py [-- PYTEST ARGS]
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OUT = "INFOGATHER_TEST_CPU"  # the folder the plug-in writes its records in (one file per process)


def _cpu() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """The plug-in: one record per test, appended to this process's file."""
    wall, cpu = time.perf_counter(), _cpu()
    yield
    record = {"id": item.nodeid, "wall": time.perf_counter() - wall, "cpu": _cpu() - cpu,
              "slow": item.get_closest_marker("slow") is not None}
    with open(Path(os.environ[OUT]) / f"{os.getpid()}.jsonl", "a") as f:
        f.write(json.dumps(record) + "\n")


def busy_seconds() -> float:
    """The machine's CPU seconds spent so far, all processes (/proc/stat: all but idle and iowait)."""
    fields = [int(x) for x in open("/proc/stat").readline().split()[1:]]
    return (sum(fields) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")


def summary(records: list[dict], wall: float) -> str:
    cpu = sum(r["cpu"] for r in records)
    slow = [r for r in records if r["slow"]]
    lines = [f"{len(records)} tests in {wall:.0f} s of wall time; CPU seen {cpu:.0f} s "
             f"(two cores: at least {cpu / 2:.0f} s of wall time); the {len(slow)} slow tests "
             f"{sum(r['cpu'] for r in slow):.0f} s of it", "", "files by CPU (s): cpu  wall  tests"]
    files = defaultdict(lambda: [0.0, 0.0, 0])
    for r in records:
        entry = files[r["id"].split("::")[0]]
        entry[0] += r["cpu"]
        entry[1] += r["wall"]
        entry[2] += 1
    for name, (c, w, n) in sorted(files.items(), key=lambda kv: -kv[1][0])[:25]:
        lines.append(f"  {c:7.1f} {w:7.1f} {n:4d}  {name}")
    lines += ["", "tests that wait most (s): wall  cpu"]
    for r in sorted(records, key=lambda r: r["cpu"] - r["wall"])[:15]:
        lines.append(f"  {r['wall']:7.1f} {r['cpu']:7.1f}  {r['id']}")
    return "\n".join(lines)


def main() -> int:
    args = sys.argv[1:]
    if args[:1] == ["--"]:
        args = args[1:]
    with tempfile.TemporaryDirectory() as folder:
        env = dict(os.environ, **{OUT: folder})  # the plug-in by its package path: bench/ itself on the path
        # would shadow the `learners` package with bench/learners.py in the tests' workers
        start, busy = time.perf_counter(), busy_seconds()
        done = subprocess.run([sys.executable, "-m", "pytest", "-p", "bench.testrun", "-q", *args], cwd=ROOT, env=env)
        wall, busy = time.perf_counter() - start, busy_seconds() - busy
        records = [json.loads(line) for path in Path(folder).glob("*.jsonl") for line in path.read_text().splitlines()]
    print(summary(records, wall))
    print(f"\nthe machine's busy CPU over the run: {busy:.0f} s (every process; right only when nothing else runs)")
    return done.returncode


if __name__ == "__main__":
    sys.exit(main())
