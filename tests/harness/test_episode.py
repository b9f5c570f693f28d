"""The episode loop: horizon, budget, feasibility, reward bookkeeping."""

import numpy as np
import pytest

from harness.spec.config import ProblemSpec
from harness.episode import PolicyError, run_episode
from harness.contracts.policy import Policy
from harness.contracts.problem import Problem
from harness.sensing.voxels import popcount
from heuristics.random_policy import RandomPolicy
from oracles.greedy import GreedyOracle
from tests.conftest import instance_2d


@pytest.fixture(scope="module")
def instance():
    return instance_2d("blocks", 25, 2, half=4.0)


@pytest.mark.parametrize("policy", [RandomPolicy, GreedyOracle])
@pytest.mark.parametrize("budget", [2.0, 6.0, 15.0])
def test_budget_and_horizon_respected(instance, policy, budget):
    problem = Problem(ProblemSpec(kind="hidden_con", T=8, budget=budget), instance.distances)
    for seed in range(3):
        result = run_episode(policy(), instance, problem, seed)
        assert result.travel <= budget + 1e-9
        assert result.steps <= 8
        assert len(result.nodes) == result.steps + 1 == len(set(result.nodes))
        assert len(result.rewards) == 8 and len(result.cumulative) == 9
        travel = sum(instance.distances[a, b] for a, b in zip(result.nodes, result.nodes[1:]))
        assert travel == pytest.approx(result.travel)


def test_rewards_are_normalised_marginal_gains(instance):
    problem = Problem(ProblemSpec(kind="hidden_unc", T=24), instance.distances)
    result = run_episode(RandomPolicy(), instance, problem, 1)
    np.testing.assert_allclose(np.cumsum([result.cumulative[0], *result.rewards]), result.cumulative, atol=1e-12)
    assert all(r >= 0 for r in result.rewards)
    assert result.cumulative[-1] == pytest.approx(1.0)  # every node visited: everything visible is seen
    union = np.bitwise_or.reduce(instance.covered[result.nodes], axis=0)
    assert int(popcount(union)) == instance.visible_count


def test_episode_ends_when_nothing_is_feasible(instance):
    problem = Problem(ProblemSpec(kind="hidden_con", T=10, budget=1e-3), instance.distances)
    result = run_episode(RandomPolicy(), instance, problem, 0)
    assert result.steps == 0 and result.nodes == [instance.start]
    assert result.cumulative == [result.cumulative[0]] * 11


def test_infeasible_action_is_an_error(instance):
    class Revisit(Policy):
        def act(self, obs, world=None):
            return obs.current

    with pytest.raises(PolicyError, match="not feasible"):
        run_episode(Revisit(), instance, Problem(ProblemSpec(T=3), instance.distances), 0)


def test_random_is_seeded(instance):
    problem = Problem(ProblemSpec(T=6), instance.distances)
    a = run_episode(RandomPolicy(), instance, problem, 42).nodes
    b = run_episode(RandomPolicy(), instance, problem, 42).nodes
    c = run_episode(RandomPolicy(), instance, problem, 43).nodes
    assert a == b and a != c
