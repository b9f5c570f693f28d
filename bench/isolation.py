"""Benchmark policy isolation: episodes per second on the quickstart's datasets and
policies (the learner left out: it needs training), in-process and with
`isolation: process`, one worker, instances cached, the policy server already started.
Also the server's start-up time. Prints its figures.

    .venv/bin/python bench/isolation.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.running import planning, runner  # noqa: E402
from harness.running.executors import LocalExecutor  # noqa: E402
from harness.running.store import Store  # noqa: E402
from harness.suite import load_suite, resolve_suite  # noqa: E402

WARM = 7  # one of each policy: imports, compiled kernels, the server's start


def resolved_quickstart(isolation: str, test: int):
    base = load_suite(ROOT / "suites" / "quickstart.yaml").suite
    datasets = [d.model_copy(update={"test": test, "train": 0}) for d in base.datasets]
    policies = [p for p in base.policies if p.id != "reward_agg"]
    return resolve_suite(base.model_copy(update={"datasets": datasets, "policies": policies,
                                                 "isolation": isolation}))


def episodes_per_second(resolved, cache_dir: Path) -> tuple[float, int]:
    units = sorted(planning.plan(resolved), key=lambda u: (u.instance_key, u.policy_index))
    with tempfile.TemporaryDirectory() as tmp, LocalExecutor(1) as executor:
        store = Store(Path(tmp), resolved.suite.name)
        runner.render(planning.missing_worlds(units, cache_dir), resolved, executor, cache_dir)
        runner.execute(units[:WARM], resolved, executor, store, cache_dir)
        start = time.perf_counter()
        failures = runner.execute(units[WARM:], resolved, executor, store, cache_dir)
        seconds = time.perf_counter() - start
        store.close()
    assert not failures, failures[0]
    return (len(units) - WARM) / seconds, len(units) - WARM


def main() -> None:
    from harness.running.isolation import PolicyServer

    start = time.perf_counter()
    PolicyServer([]).close()
    print(f"policy server start-up: {time.perf_counter() - start:.2f} s (once per worker)")
    with tempfile.TemporaryDirectory() as cache:
        figures = {}
        for isolation in ("none", "process", "none", "process"):  # twice each, best kept
            rate, count = episodes_per_second(resolved_quickstart(isolation, 12), Path(cache))
            figures[isolation] = max(figures.get(isolation, 0.0), rate)
        print(f"quickstart datasets, 6 policies, {count} timed episodes, 1 worker: in-process "
              f"{figures['none']:.1f} episodes/s, isolation: process {figures['process']:.1f} episodes/s "
              f"(cost {100 * (1 - figures['process'] / figures['none']):.0f}% of throughput)")


if __name__ == "__main__":
    main()
