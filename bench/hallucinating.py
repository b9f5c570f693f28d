"""Benchmark `oracle_hallucinating`: on the paper's 2D parallel lines (suites/paper/fig3_2d.yaml:
|A| = 300, T = 30) and the 3D desk (suites/paper/desk_3d.yaml: |A| = 50, T = 10), each
with a bank of M = 50 train worlds, the time to render the bank at a test world's pose graph
(apart: it is cached by bank world and pose graph geometry) and the time of an episode's
decisions once it is rendered, for Hidden-Unc (expected one-step gain) and Hidden-Con
(expected GCB reward-to-go on the top worlds and actions). In-process, one core.
Targets: <= 2 s per 2D episode and <= 5 s per 3D episode after the bank is rendered.

    .venv/bin/python bench/hallucinating.py [test worlds per case, default 3]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.spec.config import ProblemSpec  # noqa: E402
from harness.episode import run_episode  # noqa: E402
from harness.contracts.learner import TrainSplit  # noqa: E402
from harness.contracts.problem import Problem  # noqa: E402
from harness.seeding import derive_seed  # noqa: E402
from harness.sensing.instance import render_instance  # noqa: E402
from harness.spec.suite import load_suite  # noqa: E402
from oracles.hallucinating import HallucinatingOracle  # noqa: E402

BANK = 50
CASES = [  # (suite, dataset index, label, problems, target seconds per episode)
    ("fig3_2d.yaml", 0, "2D parallel lines, |A|=300, T=30",
     [ProblemSpec(kind="hidden_unc", T=30), ProblemSpec(kind="hidden_con", T=30, budget=20.0)], 2.0),
    ("desk_3d.yaml", 0, "3D office desk, |A|=50, T=10",
     [ProblemSpec(kind="hidden_unc", T=10), ProblemSpec(kind="hidden_con", T=10, budget=4.0)], 5.0),
]


def main() -> None:
    tests = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    for suite, index, label, problems, target in CASES:
        resolved = load_suite(ROOT / "suites" / "paper" / suite)
        dataset = resolved.datasets[index]
        root = resolved.suite.seed
        started = time.perf_counter()
        train = TrainSplit(tuple(render_instance(dataset, derive_seed(root, "world", dataset.name, "train", i))
                                 for i in range(BANK)), frozenset(), dataset=dataset)
        train_seconds = time.perf_counter() - started
        worlds = [render_instance(dataset, derive_seed(root, "world", dataset.name, "test", i)) for i in range(tests)]
        print(f"{label}: bank of {BANK} train worlds (rendered at their own pose graphs in {train_seconds:.1f} s)")
        for spec in problems:
            policy = HallucinatingOracle(bank_size=BANK, validation_worlds=0).fit(train, spec).policy_
            renders, episodes, steps = [], [], 0
            for k, world in enumerate(worlds):
                problem = Problem(spec, world.distances)
                run_episode(policy, world, problem, k)  # renders the bank at this world's pose graph (or finds it)
                renders.append(sum(policy.render_seconds))
                started = time.perf_counter()
                result = run_episode(policy, world, problem, k)
                episodes.append(time.perf_counter() - started)
                steps += result.steps
            per_world = [r / BANK for r in renders if r > 0]
            render_text = (f"bank rendering {statistics.mean([r for r in renders if r > 0]):.1f} s per new pose graph "
                           f"({1000 * statistics.mean(per_world):.0f} ms per bank world), "
                           f"{sum(1 for r in renders if r == 0)} of {tests} pose graphs found cached"
                           if per_world else f"bank rendering: all {tests} pose graphs found cached")
            mean = statistics.mean(episodes)
            print(f"  {spec.kind}{'' if spec.budget is None else f' (B={spec.budget:g})'}: {render_text}; "
                  f"episode after rendering {mean:.2f} s (max {max(episodes):.2f} s, "
                  f"{1000 * sum(episodes) / max(steps, 1):.0f} ms per step) [target <= {target:g} s: "
                  f"{'met' if mean <= target else 'NOT met'}]")


if __name__ == "__main__":
    main()
