"""Benchmark what a fork costs as a process grows: the machine's CPU (user and kernel, from
/proc/stat, so the kernel's page-table work counts) per fork-and-exit of this process,
after it has imported more and more of what a fork server holds: numpy, the policy side
of the harness with the belief-free built-in policies (what their server holds), numba,
the information-gain heuristics, then the belief's compiled kernels warmed on a synthetic
pose graph (what the other policies' server holds, besides the current pose graph's rays). A policy process is such a fork (two, when sandboxed:
its own PID namespace needs one more), so its start costs what the server it is forked
from holds. Prints its figures; run it with nothing else running.

    .venv/bin/python bench/forks.py [--cycles 40]
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _busy_ticks() -> int:
    with open("/proc/stat") as f:
        user, nice, system, idle, iowait, irq, softirq, *_ = map(int, f.readline().split()[1:])
    return user + nice + system + irq + softirq


def _resident() -> tuple[float, float]:
    fields = {}
    with open("/proc/self/status") as f:
        for line in f:
            name, _, value = line.partition(":")
            fields[name] = value.split()
    return int(fields["VmRSS"][0]) / 1024, int(fields["RssAnon"][0]) / 1024


def fork_cost(cycles: int, batches: int = 3) -> float:
    """Milliseconds of the machine's CPU per fork of this process whose child exits at once
    (the least of `batches` batches: the VM's neighbours only ever add to it)."""
    costs = []
    for _ in range(batches):
        start = _busy_ticks()
        for _ in range(cycles):
            pid = os.fork()
            if pid == 0:
                os._exit(0)
            os.waitpid(pid, 0)
        time.sleep(0.3)  # the kernel's teardown of the last children
        costs.append((_busy_ticks() - start) * 1000 / os.sysconf("SC_CLK_TCK") / cycles)
    return min(costs)


def _warm_kernels() -> None:
    import numpy as np

    from harness.running.preparation import SensorGeometry, warm_belief_kernels
    from harness.sensing.voxels import Grid

    n = 12
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    positions = np.column_stack([4 + 3 * np.cos(angles), 4 + 3 * np.sin(angles), np.full(n, 0.5)])
    rays = np.linspace(-0.5, 0.5, 61)
    directions = np.column_stack([np.cos(rays), np.sin(rays), np.zeros(61)])
    warm_belief_kernels(SensorGeometry(Grid((0.0, 0.0, 0.45), 0.1, (80, 80, 1)), directions, (1, 61), 4.0, positions,
                                       np.repeat(np.eye(3)[None], n, axis=0)), None)


def _policies(*ids: str):
    def resolve() -> None:
        importlib.import_module("harness.running.policy_process")
        from harness import registry

        for policy in ids:
            registry.resolve("policy", policy)
    return resolve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=40)
    args = parser.parse_args()
    stages = [("the interpreter alone", lambda: None), ("numpy", lambda: importlib.import_module("numpy")),
              ("the policy side, random and lawnmower", _policies("random", "lawnmower")),  # the belief-free server
              ("numba", lambda: importlib.import_module("numba")),
              ("the information-gain heuristics", _policies("average_entropy", "rear_side_voxel", "occlusion_aware")),
              ("the belief's kernels, warmed", _warm_kernels)]
    print(f"fork and exit, ms of CPU per fork (mean of {args.cycles}, least of 3 batches), after importing in turn:")
    for label, step in stages:
        step()
        resident, anonymous = _resident()
        print(f"  {label:40s} {fork_cost(args.cycles):6.1f} ms   ({resident:4.0f} MB resident, "
              f"{anonymous:4.0f} MB anonymous)")


if __name__ == "__main__":
    main()
