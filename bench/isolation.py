"""Benchmark policy isolation: episodes per second on the quickstart's datasets and
policies (the learner left out: it needs training), one worker, instances cached, every
policy's process already started: in-process (`isolation: none`), in plain policy
processes, and in bubblewrap sandboxes (the default where bwrap runs). Also the start of
one policy process (until it answers, and its first step, which loads the compiled
kernels), sandboxed and plain. Prints its figures.

    .venv/bin/python bench/isolation.py
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.config import PolicySpec, ProblemSpec  # noqa: E402
from harness.episode import Episode  # noqa: E402
from harness.problem import Problem  # noqa: E402
from harness.running import planning, runner  # noqa: E402
from harness.running.executors import LocalExecutor  # noqa: E402
from harness.running.isolation import (Containment, IsolatedPolicy, close_policy_processes,  # noqa: E402
                                       policy_process, sensor_geometry)
from harness.running.store import Store  # noqa: E402
from harness.sandbox import bwrap_status  # noqa: E402
from harness.seeding import generator  # noqa: E402
from harness.sensing.instance import build_instance  # noqa: E402
from harness.suite import load_suite, resolve_suite  # noqa: E402

WARM = 7  # one of each policy: imports, compiled kernels, each policy process's start


def resolved_quickstart(isolation: str, test: int):
    base = load_suite(ROOT / "suites" / "quickstart.yaml").suite
    datasets = [d.model_copy(update={"test": test, "train": 0}) for d in base.datasets]
    policies = [p for p in base.policies if p.id != "reward_agg"]
    return resolve_suite(base.model_copy(update={"datasets": datasets, "policies": policies,
                                                 "isolation": isolation}))


def episodes_per_second(resolved, cache_dir: Path, how) -> tuple[float, int]:
    units = sorted(planning.plan(resolved), key=lambda u: (u.instance_key, u.policy_index))
    original = runner.containment
    runner.containment = lambda _resolved: how  # the mode under test
    try:
        with tempfile.TemporaryDirectory() as tmp, LocalExecutor(1) as executor:
            store = Store(Path(tmp), resolved.suite.name)
            runner.render(runner.missing_worlds(units, cache_dir), resolved, executor, cache_dir)
            runner.execute(units[:WARM], resolved, executor, store, cache_dir)
            start = time.perf_counter()
            failures = runner.execute(units[WARM:], resolved, executor, store, cache_dir)
            seconds = time.perf_counter() - start
            store.close()
    finally:
        runner.containment = original
        close_policy_processes()
    assert not failures, failures[0]
    return (len(units) - WARM) / seconds, len(units) - WARM


def startup(how: Containment, instance, runs: int = 5) -> tuple[float, float]:
    """Median seconds until a fresh policy process answers, and for its first step."""
    spec = PolicySpec(id="rear_side_voxel")
    ready, first = [], []
    for _ in range(runs):
        close_policy_processes()
        start = time.perf_counter()
        policy_process(spec, None, how)
        ready.append(time.perf_counter() - start)
        policy = IsolatedPolicy(spec, None, sensor_geometry(instance), None, how)
        episode = Episode(instance, Problem(ProblemSpec(kind="hidden_unc", T=4), instance.distances))
        start = time.perf_counter()
        policy.reset(generator(0), episode.graph, episode.problem)
        policy.act(episode.observation())
        first.append(time.perf_counter() - start)
    close_policy_processes()
    return statistics.median(ready), statistics.median(first)


def main() -> None:
    usable, why = bwrap_status()
    limits = {"step_seconds": 600.0, "episode_seconds": 7200.0}
    modes = {"in-process (isolation: none)": None, "plain policy processes": Containment(False, **limits)}
    if usable:
        modes["bubblewrap sandboxes (the default)"] = Containment(True, **limits)
    else:
        print(f"(no sandbox figures: {why})")
    with tempfile.TemporaryDirectory() as cache:
        figures = {}
        for _ in range(2):  # twice each, best kept
            for label, how in modes.items():
                rate, count = episodes_per_second(resolved_quickstart("process", 12), Path(cache), how)
                figures[label] = max(figures.get(label, 0.0), rate)
        resolved = resolved_quickstart("process", 1)
        instance = build_instance(resolved.datasets[0], planning.worlds(resolved, "test")[0].seed, Path(cache))
        starts = {label: startup(how, instance) for label, how in modes.items() if how is not None}
    base = figures["in-process (isolation: none)"]
    print(f"quickstart datasets, 6 policies, {count} timed episodes, 1 worker (episodes/s, best of 2):")
    for label, rate in figures.items():
        cost = "" if how is None and rate == base else f"  (cost {100 * (1 - rate / base):.0f}% of throughput)"
        print(f"  {label:36s} {rate:6.1f}{cost if rate != base else ''}")
    print("one policy process (rear_side_voxel, office desk), median of 5:")
    for label, (ready, first) in starts.items():
        print(f"  {label:36s} answers after {ready:.2f} s; its first step (kernels loaded) {first:.2f} s")


if __name__ == "__main__":
    main()
