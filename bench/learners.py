"""Benchmark `reward_agg`: training time per iteration, and evaluation time per episode of
the learned policy, in a 2D (T=30, |A|=300), a 3D (T=10, |A|=50) and a 3D (T=30, |A|=300)
setting. Prints its figures.

    .venv/bin/python bench/learners.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from harness.belief import belief_factory  # noqa: E402
from harness.spec.config import DatasetSpec, PoseGraphSpec, ProblemSpec  # noqa: E402
from harness.spec.suite import resolve_dataset  # noqa: E402
from harness.episode import run_episode  # noqa: E402
from harness.sensing.instance import render_instance  # noqa: E402
from harness.contracts.learner import TrainSplit  # noqa: E402
from harness.contracts.problem import Problem  # noqa: E402
from learners.aggrevate import RewardAgg  # noqa: E402

SETTINGS = {
    "2D parallel_lines, T=30, |A|=300": (
        DatasetSpec(name="b2", world="parallel_lines", dimension=2, test=1,
                    pose_graph=PoseGraphSpec(kind="uniform", n=300, look="random", lo=(-4.5, -4.5, 0.5),
                                             hi=(4.5, 4.5, 0.5))), 30),
    "3D office_desk, T=10, |A|=50": (
        DatasetSpec(name="b3", world="office_desk", test=1,
                    pose_graph=PoseGraphSpec(kind="dome", n=50, radius=1.3, elevation=(15, 70))), 10),
    "3D office_desk, T=30, |A|=300": (
        DatasetSpec(name="b3big", world="office_desk", test=1,
                    pose_graph=PoseGraphSpec(kind="dome", n=300, radius=1.3, elevation=(15, 70))), 30),
}


def main() -> None:
    for name, (spec, horizon) in SETTINGS.items():
        dataset = resolve_dataset(spec, None)
        start = time.perf_counter()
        train = [render_instance(dataset, seed) for seed in range(4)]
        test = [render_instance(dataset, 100 + seed) for seed in range(4)]
        render_seconds = time.perf_counter() - start
        problem = ProblemSpec(kind="hidden_unc", T=horizon)
        stamps = []
        learner = RewardAgg(iterations=3, rollins=8, random_state=0)
        start = time.perf_counter()
        learner.fit(TrainSplit(tuple(train), frozenset()), problem, progress=lambda m: stamps.append(time.perf_counter()))
        per_iteration = np.diff([start, *stamps])
        rows = learner.history_[-1]["rows"]
        factory = belief_factory(None)
        # warm (kernels loaded) on a world of its own: each timed episode is the first on its
        # world, so none of its measurements is in the scan cache (`harness.belief.scans`)
        run_episode(learner.policy_, test[3], Problem(problem, test[3].distances), 3, factory)
        times = []
        for index, instance in enumerate(test[:3]):
            result = run_episode(learner.policy_, instance, Problem(problem, instance.distances), index, factory)
            times.append(result.wall_time)
        print(f"{name}: render {render_seconds / 8:.2f} s/world; training per iteration (8 roll-ins, incl. "
              f"validation) {', '.join(f'{t:.1f}' for t in per_iteration)} s, {rows} rows at the end; "
              f"evaluation {np.mean(times):.2f} s/episode ({np.mean(times) / horizon * 1e3:.0f} ms/step)")


if __name__ == "__main__":
    main()
