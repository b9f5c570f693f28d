"""Benchmark policy isolation: episodes per second on the quickstart's datasets and
policies (the learner left out: it needs training), one worker, instances cached, every
policy's process already started (and, apart, the first episode of each policy, which
starts them): in-process (`isolation: none`), in plain policy
processes, and in bubblewrap sandboxes (the default where bwrap runs: forked from the
worker's fork server, and each a process of its own); every episode in a fresh process. Also the start of policy processes,
sandboxed and plain: forked (the server's own start, the first fork with the server's
preparation for it, a later fork) and each a process of its own, until each answers and
for its first step. Every timed pass starts without the pose graphs' rays and the scans'
marks an earlier pass left in this process (a run builds each world's once). With
`--suite`, the episodes per second on that suite's first dataset instead (its policies but
the learners, the hallucinating oracle and plug-in policies, which have no in-process
figure; its plug-ins imported where a run imports them); with `--workers N`, the quickstart's on N
workers (forked modes only). Prints its figures.

    .venv/bin/python bench/isolation.py [--suite suites/paper/fig3_2d.yaml [--test 8]] [--workers 2]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness import registry  # noqa: E402
from harness.belief import node_rays, scans  # noqa: E402
from harness.spec.config import PolicySpec, ProblemSpec  # noqa: E402
from harness.episode import Episode  # noqa: E402
from harness.contracts.learner import is_learner  # noqa: E402
from harness.contracts.problem import Problem  # noqa: E402
from harness.running import isolation, planning, runner  # noqa: E402
from harness.running.executors import LocalExecutor  # noqa: E402
from harness.running.isolation import (Containment, IsolatedPolicy, close_policy_processes,  # noqa: E402
                                       policy_process, sensor_geometry)
from harness.running.context import RunContext  # noqa: E402
from harness.running.store import Store  # noqa: E402
from harness.containment.bwrap import bwrap_status  # noqa: E402
from harness.seeding import generator  # noqa: E402
from harness.sensing.instance import build_instance  # noqa: E402
from harness.spec.suite import load_suite, resolve_suite  # noqa: E402

WARM = 7  # one of each policy: imports, compiled kernels, each policy process's start


def resolved_untrained(suite: Path, isolation: str, test: int, datasets: int | None = None):
    """`suite` (its first `datasets`) with `test` test worlds each and no train split: its
    policies but the learners and the hallucinating oracle (which need train worlds) and the
    plug-in policies (which never run in the harness's process: no in-process figure)."""
    base = load_suite(suite).suite
    kept = [d.model_copy(update={"test": test, "train": 0}) for d in base.datasets[:datasets]]
    policies = [p for p in base.policies if not is_learner(registry.resolve("policy", p.id))
                and p.id != "oracle_hallucinating" and registry.plugin_package("policy", p.id) is None]
    return resolve_suite(base.model_copy(update={"datasets": kept, "policies": policies, "isolation": isolation,
                                                 "report": base.report.model_copy(update={"compare": []})}))


def resolved_quickstart(isolation: str, test: int):
    return resolved_untrained(ROOT / "suites" / "quickstart.yaml", isolation, test)


def episodes_per_second(resolved, cache_dir: Path, how, forked: bool = True, workers: int = 1) -> tuple[float, int]:
    units = sorted(planning.plan(resolved), key=lambda u: (u.instance_key, u.policy_index))
    original = runner.containment
    runner.containment = lambda _resolved: how  # the mode under test
    isolation.USE_FORK_SERVER = forked
    try:
        with tempfile.TemporaryDirectory() as tmp, LocalExecutor(workers) as executor:
            store = Store(Path(tmp), resolved.suite.name)
            run = RunContext(resolved, Path(tmp), cache_dir, executor, store)
            runner.render(runner.missing_worlds(units, cache_dir), run)
            start = time.perf_counter()
            runner.execute(units[:WARM * workers], run)
            cold = time.perf_counter() - start
            node_rays.clear()  # every pass builds each world's rays, as a run does: none is left from the last
            scans.clear()
            start = time.perf_counter()
            failures = runner.execute(units[WARM * workers:], run)
            seconds = time.perf_counter() - start
            store.close()
    finally:
        runner.containment = original
        close_policy_processes()
        isolation.USE_FORK_SERVER = True
    assert not failures, failures[0]
    return (len(units) - WARM * workers) / seconds, len(units) - WARM * workers, cold


def _first_step(how: Containment, instance) -> float:
    spec = PolicySpec(id="rear_side_voxel")
    policy = IsolatedPolicy(spec, None, sensor_geometry(instance), None, how)
    episode = Episode(instance, Problem(ProblemSpec(kind="hidden_unc", T=4), instance.distances))
    start = time.perf_counter()
    policy.reset(generator(0), episode.graph, episode.problem)  # starts the episode's process
    policy.act(episode.observation())
    seconds = time.perf_counter() - start
    policy.close()
    return seconds


def _close_children() -> None:
    """End the policy processes, keep the fork servers."""
    for child in list(isolation._PROCESSES.values()):
        isolation.end_policy_process(child)


def startup(how: Containment, instance, forked: bool, runs: int = 5) -> dict[str, float]:
    """Median seconds until a policy process answers, and for its first step: forked from
    this process's fork server (its start and preparation timed apart, then later forks
    from it), or each a process of its own."""
    spec = PolicySpec(id="rear_side_voxel")
    geometry = sensor_geometry(instance)
    isolation.USE_FORK_SERVER = forked
    figures: dict[str, list[float]] = {}
    try:
        for _ in range(runs):
            close_policy_processes()
            start = time.perf_counter()
            if forked:
                isolation.fork_server(how)
                figures.setdefault("fork server: until it answers", []).append(time.perf_counter() - start)
                start = time.perf_counter()
            isolation.end_policy_process(policy_process(spec, None, how, geometry, None))
            label = "first policy process (server prepared for it)" if forked else "process of its own"
            figures.setdefault(f"{label}: until it answers", []).append(time.perf_counter() - start)
            figures.setdefault(f"{label}: an episode's start and first step", []).append(_first_step(how, instance))
            if forked:
                _close_children()
                start = time.perf_counter()
                isolation.end_policy_process(policy_process(spec, None, how, geometry, None))
                figures.setdefault("a later fork: until it answers", []).append(time.perf_counter() - start)
                figures.setdefault("a later fork: an episode's start and first step", []).append(_first_step(how, instance))
    finally:
        close_policy_processes()
        isolation.USE_FORK_SERVER = True
    return {label: statistics.median(values) for label, values in figures.items()}


def throughput(resolved_at, cache: Path, modes: dict, workers: int = 1) -> tuple[dict, int, dict]:
    """Best of 2 episodes/s per mode (label -> (containment, forked)), and the least
    seconds of the first episodes (one per policy, no policy process started yet)."""
    figures, count, cold = {}, 0, {}
    for _ in range(2):
        for label, (how, forked) in modes.items():
            rate, count, first = episodes_per_second(resolved_at(), cache, how, forked, workers)
            figures[label] = max(figures.get(label, 0.0), rate)
            cold[label] = min(cold.get(label, first), first)
    return figures, count, cold


def print_throughput(title: str, figures: dict, cold: dict) -> None:
    base = figures["in-process (isolation: none)"]
    print(title)
    for label, rate in figures.items():
        cost = "" if rate == base else f"  (episode time {100 * (base / rate - 1):+.0f}% against in-process)"
        print(f"  {label:48s} {rate:6.1f}{cost}")
    print(f"the first {WARM} episodes (each policy's first: its process, and the fork server, started for it), "
          "seconds, best of 2:")
    for label, seconds in cold.items():
        print(f"  {label:48s} {seconds:6.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", type=Path, help="episodes/s on this suite's first dataset instead (no start-up)")
    parser.add_argument("--test", type=int, default=8, help="its test worlds (with --suite)")
    parser.add_argument("--workers", type=int, default=1,
                        help="episodes on this many workers (more than 1: the forked modes' episodes/s only)")
    args = parser.parse_args()
    usable, why = bwrap_status()
    limits = {"step_seconds": 600.0, "episode_seconds": 7200.0, "rays": True}  # as a run with belief policies has it
    if args.suite is not None:  # its plug-ins, and the folders they are found in, as a run of it has them
        limits.update(plugins=tuple(load_suite(args.suite).suite.plugins), folders=tuple(registry.plugin_dirs()))
    modes = {"in-process (isolation: none)": (None, True), "plain policy processes": (Containment(False, **limits), True)}
    if usable:
        modes["bubblewrap sandboxes (the default)"] = (Containment(True, **limits), True)
        if args.workers == 1:
            modes["bubblewrap sandboxes, each a process of its own"] = (Containment(True, **limits), False)
    else:
        print(f"(no sandbox figures: {why})")
    if args.suite is not None:
        with tempfile.TemporaryDirectory() as cache:
            figures, count, cold = throughput(lambda: resolved_untrained(args.suite, "process", args.test, 1),
                                              Path(cache), modes)
        print_throughput(f"{args.suite.name}, its first dataset, its untrained policies, {count} timed episodes, "
                         "1 worker (episodes/s, best of 2):", figures, cold)
        return
    if args.workers > 1:
        with tempfile.TemporaryDirectory() as cache:
            figures, count, cold = throughput(lambda: resolved_quickstart("process", 12), Path(cache), modes,
                                              args.workers)
        print_throughput(f"quickstart datasets, 6 policies, {count} timed episodes, {args.workers} workers "
                         "(episodes/s, best of 2):", figures, cold)
        return
    with tempfile.TemporaryDirectory() as cache:
        figures, count, cold = throughput(lambda: resolved_quickstart("process", 12), Path(cache), modes)
        resolved = resolved_quickstart("process", 1)
        instance = build_instance(resolved.datasets[0], planning.worlds(resolved, "test")[0].seed, Path(cache))
        contained = {label: how for label, (how, forked) in modes.items() if how is not None and forked}
        starts = {(label, forked): startup(how, instance, forked)
                  for label, how in contained.items() for forked in (True, False)}
    print_throughput(f"quickstart datasets, 6 policies, {count} timed episodes, 1 worker (episodes/s, best of 2):",
                     figures, cold)
    print("policy processes (rear_side_voxel, office desk; first steps load or run the compiled kernels), median of 5:")
    for (label, forked), values in starts.items():
        print(f"  {label}, {'forked from a fork server (the default)' if forked else 'each a process of its own'}:")
        for what, seconds in values.items():
            print(f"    {what:58s} {seconds:.3f} s")


if __name__ == "__main__":
    main()
