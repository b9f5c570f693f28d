"""GCB: never over budget or horizon; near the exact optimum on tiny instances; Q-values."""

import numpy as np
import pytest

from harness.spec.config import ProblemSpec
from harness.episode import run_episode
from harness.contracts.policy import GroundTruth
from harness.contracts.problem import Problem, State
from harness.sensing.voxels import pack_bits
from oracles.exact import exact_best
from oracles.gcb import GCBOracle, gcb_plan, path_cost, q_values, two_opt
from oracles.greedy import GreedyOracle
from tests.oracles.test_greedy import _tiny


def random_coverage(rng, n=8, voxels=60):
    """Random sets with spatial structure: nodes near each other see overlapping voxels."""
    positions = rng.uniform(0, 10, size=(n, 2))
    centres = rng.uniform(0, 10, size=(voxels, 2))
    radius = rng.uniform(2.0, 4.0, size=n)
    sees = np.linalg.norm(positions[:, None] - centres[None], axis=2) < radius[:, None]
    distances = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    return pack_bits(sees), distances


RATIOS = {}


@pytest.mark.parametrize("budget_scale", [0.6, 1.0, 2.0])
def test_gcb_near_exact_optimum(budget_scale):
    rng = np.random.default_rng(int(budget_scale * 10))
    ratios = []
    for _ in range(40):
        bits, distances = random_coverage(rng)
        budget = budget_scale * float(np.median(distances))
        covered = bits[0].copy()
        candidates = np.arange(1, len(bits))
        plan = gcb_plan(bits, covered, distances, 0, candidates, budget, 3)
        best, _ = exact_best(bits, covered, distances, 0, candidates, budget, 3)
        assert plan.cost <= budget + 1e-9 and len(plan.route) <= 3
        assert path_cost(distances, 0, plan.route) == pytest.approx(plan.cost)
        assert plan.value <= best
        if best:
            ratios.append(plan.value / best)
    RATIOS[budget_scale] = float(np.mean(ratios))
    print(f"GCB / optimum at budget {budget_scale} x median distance: mean {np.mean(ratios):.3f}, "
          f"min {np.min(ratios):.3f} over {len(ratios)} instances")
    assert np.mean(ratios) >= 0.8


def test_greedy_bound_on_random_sets():
    rng = np.random.default_rng(5)
    ratios = []
    for _ in range(40):
        bits, distances = random_coverage(rng)
        covered = bits[0].copy()
        plan = gcb_plan(bits, covered, distances, 0, np.arange(1, len(bits)), None, 3)  # plain greedy
        best, _ = exact_best(bits, covered, distances, 0, np.arange(1, len(bits)), None, 3)
        if best:
            ratios.append(plan.value / best)
    print(f"greedy / optimum (known_unc, 3 steps): mean {np.mean(ratios):.3f}, min {np.min(ratios):.3f}")
    assert min(ratios) >= 1 - 1 / np.e


@pytest.mark.parametrize("seed", range(3))
def test_gcb_policy_respects_budget_and_horizon(seed):
    instance = _tiny(seed, "blocks", n=12)
    for budget in (3.0, 8.0, 20.0):
        problem = Problem(ProblemSpec(kind="known_con", T=5, budget=budget), instance.distances)
        result = run_episode(GCBOracle(), instance, problem, 0)
        assert result.travel <= budget + 1e-9 and result.steps <= 5


def test_gcb_policy_beats_greedy_when_budget_binds():
    totals = {"gcb": 0.0, "greedy": 0.0}
    for seed in range(6):
        instance = _tiny(seed, "blocks", n=14)
        problem = Problem(ProblemSpec(kind="known_con", T=6, budget=6.0), instance.distances)
        totals["gcb"] += run_episode(GCBOracle(), instance, problem, 0).final_reward
        # greedy ignores travel and runs out of budget
        totals["greedy"] += run_episode(GreedyOracle(), instance, problem, 0).final_reward
    print(f"known_con, budget 6 m: GCB {totals['gcb'] / 6:.3f}, greedy {totals['greedy'] / 6:.3f}")
    assert totals["gcb"] >= totals["greedy"]


def test_two_opt_removes_a_crossing():
    points = np.array([[0, 0], [1, 1], [1, 0], [2, 1], [2, 0]], float)
    distances = np.linalg.norm(points[:, None] - points[None], axis=2)
    route = two_opt(distances, 0, [3, 2, 1, 4])
    assert path_cost(distances, 0, route) < path_cost(distances, 0, [3, 2, 1, 4])


def test_q_values_are_reward_plus_reward_to_go():
    rng = np.random.default_rng(1)
    bits, distances = random_coverage(rng, n=7)
    problem = Problem(ProblemSpec(kind="known_con", T=3, budget=12.0), distances)
    state = State(visited=[0])
    world = GroundTruth(bits, bits[0].copy(), 60, state, problem)
    actions = np.arange(1, 7)
    q = q_values(world, 0, [0], 0.0, 3, actions)
    one_step = GreedyOracle.q_values(world, actions)
    assert np.all(q >= one_step - 1e-12)
    for action, value in zip(actions, q):
        after = bits[0] | bits[action]
        rest = [v for v in range(1, 7) if v != action]
        best, _ = exact_best(bits, after, distances, action, rest, 12.0 - distances[0, action], 2)
        assert value <= (one_step[action - 1] * 60 + best) / 60 + 1e-12
