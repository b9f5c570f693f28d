"""Benchmark what the training stage no longer repeats, on the fig3 2D lines (|A|=300 nodes,
the 180-degree laser): `reward_ft` with its roll-ins resumed from the latest roll-in on the
same world against roll-ins from step 0 (both in-process), and `reward_agg` with its
validation episodes and forest fits spread over 2 workers against all of it in one
process. Each pair trains the same model (checked); prints wall times and roll-in steps.

    .venv/bin/python bench/training.py [--quick]    # --quick: T=15, 20 train worlds, m=10
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from harness.spec.config import DatasetSpec, PoseGraphSpec, ProblemSpec  # noqa: E402
from harness.contracts.learner import TrainSplit  # noqa: E402
from harness.running.executors import LocalExecutor  # noqa: E402
from harness.running.training import InstanceHandle  # noqa: E402
from harness.sensing.instance import build_instance  # noqa: E402
from harness.spec.suite import resolve_dataset  # noqa: E402
from learners import rollins  # noqa: E402
from learners.aggrevate import RewardAgg  # noqa: E402
from learners.forward_training import RewardFT  # noqa: E402

PAPER = {"label": "absolute", "actions": "uniform", "rollin_step": "drawn", "features": "paper"}


def same_model(a, b, width: int) -> bool:
    x = np.random.default_rng(0).uniform(size=(64, width))
    return all(np.array_equal(p.predict(x), q.predict(x)) for p, q in zip(a.policy_.regressors, b.policy_.regressors))


def main() -> None:
    quick = "--quick" in sys.argv
    horizon, n_train, m = (15, 20, 10) if quick else (30, 40, 20)
    dataset = resolve_dataset(DatasetSpec(
        name="lines", world="parallel_lines", dimension=2, train=n_train, test=1,
        pose_graph=PoseGraphSpec(kind="uniform", n=300, look="random", lo=(-4.5, -4.5, 0.5), hi=(4.5, 4.5, 0.5))),
        None)
    problem = ProblemSpec(kind="hidden_unc", T=horizon)
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        worlds = tuple(build_instance(dataset, seed, Path(tmp)) for seed in range(n_train))
        handles = tuple(InstanceHandle(dataset, seed, w.key, tmp) for seed, w in enumerate(worlds))
        print(f"{n_train} train worlds of the 2D lines, T={horizon}, m={m}: rendered in "
              f"{time.perf_counter() - started:.1f} s")
        serial = TrainSplit(worlds, frozenset())

        steps = []
        original = rollins.roll_in
        rollins.roll_in = lambda episode, r, *a: steps.append(r.steps - episode.state.t) or original(episode, r, *a)
        timings, models = {}, {}
        for label, budget in (("from step 0", 0), ("resumed", rollins.PREFIX_BYTES)):
            rollins.PREFIX_BYTES, steps[:] = budget, []
            started = time.perf_counter()
            models[label] = RewardFT(rollins=m, random_state=1, **PAPER).fit(serial, problem)
            timings[label] = (time.perf_counter() - started, sum(steps))
        rollins.roll_in = original
        for label, (seconds, stepped) in timings.items():
            print(f"  reward_ft, roll-ins {label:<12} {seconds:6.1f} s  ({stepped} roll-in steps)")
        print(f"  same forests: {same_model(models['from step 0'], models['resumed'], 15)}")

        agg = dict(iterations=3, rollins=m, random_state=1, **PAPER)
        started = time.perf_counter()
        alone = RewardAgg(**agg).fit(serial, problem)
        one = time.perf_counter() - started
        with LocalExecutor(2) as executor:
            pooled_split = TrainSplit(worlds, frozenset(), handles=handles,
                                      map=lambda fn, args: list(executor.run(fn, args)))
            started = time.perf_counter()
            pooled = RewardAgg(**agg).fit(pooled_split, problem)
            two = time.perf_counter() - started
        print(f"  reward_agg (3 iterations), in one process {one:6.1f} s, on 2 workers {two:6.1f} s "
              f"(same forests: {same_model(alone, pooled, 15)})")


if __name__ == "__main__":
    main()
