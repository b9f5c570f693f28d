"""Probe the hallucinating oracle's settings on train-split worlds only: a bank of the first
`bank` train worlds of a suite's dataset, played on the next `played` train worlds (never a
test world), against `rear_side_voxel` and the clairvoyant oracle; prints the mean final
reward of each (tolerance, floor) pair, or on a budgeted dataset of each Hidden-Con
shortlist rule at the default likelihood, and its difference to the heuristic.

    .venv/bin/python scripts/hallucinating_probe.py SUITE DATASET_INDEX [bank] [played]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.belief import belief_factory  # noqa: E402
from harness.episode import run_episode  # noqa: E402
from harness.contracts.learner import TrainSplit  # noqa: E402
from harness.contracts.problem import Problem  # noqa: E402
from harness.registry import resolve  # noqa: E402
from harness.seeding import derive_seed  # noqa: E402
from harness.sensing.instance import render_instance  # noqa: E402
from harness.spec.suite import load_suite  # noqa: E402
from oracles.hallucinating import HallucinatingOracle  # noqa: E402

SETTINGS = [(None, 0.05), (0.2, 0.05), (0.5, 0.05), (0.2, 0.3), (0.5, 0.3), (None, 1.0)]  # (tolerance, floor)
SHORTLISTS = ("gain", "gain_and_ratio")


def main() -> None:
    suite, index = Path(sys.argv[1]), int(sys.argv[2])
    bank, played = (int(sys.argv[3]) if len(sys.argv) > 3 else 40), (int(sys.argv[4]) if len(sys.argv) > 4 else 6)
    resolved = load_suite(suite)
    dataset = resolved.datasets[index]
    worlds = [render_instance(dataset, derive_seed(resolved.suite.seed, "world", dataset.name, "train", i))
              for i in range(bank + played)]
    train, others = TrainSplit(tuple(worlds[:bank]), frozenset(), dataset=dataset), worlds[bank:]

    def mean(policy, belief=False, clairvoyant=None) -> np.ndarray:
        return np.array([run_episode(policy, w, Problem(dataset.problem, w.distances), derive_seed(0, "probe", k),
                                     belief_factory(resolved.suite.belief) if belief else None, clairvoyant).final_reward
                         for k, w in enumerate(others)])

    heuristic = mean(resolve("policy", "rear_side_voxel")(), belief=True)
    oracle = resolve("policy", "oracle_gcb" if dataset.problem.budget is not None else "oracle_greedy")
    print(f"{dataset.name}: bank {bank} train worlds, {played} others played; rear_side_voxel {heuristic.mean():.3f}, "
          f"clairvoyant oracle {mean(oracle(), clairvoyant=True).mean():.3f}")
    budgeted = dataset.problem.budget is not None
    settings = [{"shortlist": rule} for rule in SHORTLISTS] if budgeted else \
        [{"tolerance": tolerance, "floor": floor} for tolerance, floor in SETTINGS]
    for setting in settings:
        started = time.perf_counter()
        fitted = HallucinatingOracle(bank_size=bank, validation_worlds=0, **setting)
        scores = mean(fitted.fit(train, dataset.problem).policy_)
        print(f"  {setting}: {scores.mean():.3f} ({(scores - heuristic).mean():+.3f} to the heuristic; "
              f"{time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
