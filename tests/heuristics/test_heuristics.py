"""Information-gain heuristics, the feature matrix and the lawnmower floor."""

import numpy as np
import pytest

from harness import registry
from harness.belief import belief_factory
from harness.spec.config import ProblemSpec
from harness.episode import run_episode
from harness.belief.features import FEATURES, FeatureSpec, feature_matrix
from harness.belief.kernels import METRICS
from harness.contracts.problem import Problem
from heuristics.information_gain import DEFAULT_CONSTRAINED_LAMBDA, InformationGainPolicy
from heuristics.lawnmower import Lawnmower, sweep_order
from tests.conftest import instance_2d


@pytest.fixture(scope="module")
def instance():
    return instance_2d("parallel_lines", 30, 4)


class Recorder(InformationGainPolicy):
    metric = "rear_side_voxel"

    def act(self, obs, world=None):
        self.last_obs = obs
        candidates, features = feature_matrix(obs)
        self.features = features
        return super().act(obs)


@pytest.mark.parametrize("metric", METRICS)
def test_every_metric_policy_is_registered_and_runs(instance, metric):
    policy_cls = registry.resolve("policy", metric)
    assert policy_cls.metric == metric and policy_cls.needs_belief
    result = run_episode(policy_cls(), instance, Problem(ProblemSpec(T=5), instance.distances), 0,
                         belief_factory(None))
    assert result.steps == 5 and len(set(result.nodes)) == 6


def test_feature_matrix_shape_and_motion_features(instance):
    policy = Recorder()
    run_episode(policy, instance, Problem(ProblemSpec(kind="hidden_con", T=3, budget=40.0), instance.distances), 0,
                belief_factory(None))
    obs, features = policy.last_obs, policy.features
    candidates = np.flatnonzero(obs.feasible)
    assert features.shape == (len(candidates), len(FEATURES)) == (len(candidates), 15)
    motion = features[:, len(METRICS):]
    np.testing.assert_allclose(motion[:, 0], obs.travel)
    # translation in the current camera frame has the Euclidean length of the move
    np.testing.assert_allclose(np.linalg.norm(motion[:, 1:4], axis=1), obs.graph.distances[obs.current, candidates])
    assert np.all(np.linalg.norm(motion[:, 4:7], axis=1) <= np.pi + 1e-9)
    np.testing.assert_allclose(motion[:, 7], obs.t / 3)
    np.testing.assert_allclose(motion[:, 8], (40.0 - obs.travel) / 40.0)


def test_policy_picks_the_best_normalised_score(instance):
    policy = registry.resolve("policy", "unobserved_voxel")(**{"lambda": 0.0})
    problem = Problem(ProblemSpec(T=1), instance.distances)
    chosen = run_episode(policy, instance, problem, 0, belief_factory(None)).nodes[1]
    # recompute by hand on the start node's belief
    belief = belief_factory(None)(instance)
    start = instance.start
    belief.update(instance.positions[start], instance.rotations[start], instance.directions, instance.ranges[start],
                  instance.hit_kind[start] >= 0)
    candidates = np.array([v for v in range(instance.n_nodes) if v != start])
    values = belief.ig(instance.positions[candidates], instance.rotations[candidates])[:, 2]
    assert chosen == candidates[np.argmax(values)]


def test_motion_penalty_defaults_and_effect(instance):
    unc = Problem(ProblemSpec(T=6), instance.distances)
    con = Problem(ProblemSpec(kind="hidden_con", T=6, budget=100.0), instance.distances)
    policy = registry.resolve("policy", "average_entropy")()
    policy.reset(np.random.default_rng(0), None, unc)
    assert policy.penalty_ == 0.0
    policy.reset(np.random.default_rng(0), None, con)
    assert policy.penalty_ == DEFAULT_CONSTRAINED_LAMBDA
    far = run_episode(registry.resolve("policy", "average_entropy")(**{"lambda": 0.0}), instance, con, 0,
                      belief_factory(None))
    near = run_episode(registry.resolve("policy", "average_entropy")(**{"lambda": 50.0}), instance, con, 0,
                       belief_factory(None))
    assert near.travel < far.travel


def test_lawnmower_sweeps_in_bands():
    positions = np.array([[x, y, 0.0] for y in range(4) for x in range(4)], float)
    order = sweep_order(positions, start=0)
    assert order[0] == 0 and sorted(order) == list(range(16))
    steps = np.linalg.norm(np.diff(positions[order], axis=0), axis=1)
    assert steps.max() <= np.sqrt(2) + 1e-9  # neighbours only: a sweep, not a jump


def test_lawnmower_is_deterministic(instance):
    problem = Problem(ProblemSpec(T=8), instance.distances)
    assert run_episode(Lawnmower(), instance, problem, 0).nodes == run_episode(Lawnmower(), instance, problem, 99).nodes


def test_relative_features_scale_each_metric_by_the_best_candidate(instance):
    from harness.belief.features import RELATIVE

    policy = Recorder()
    run_episode(policy, instance, Problem(ProblemSpec(T=2), instance.distances), 0, belief_factory(None))
    obs = policy.last_obs
    candidates, plain = feature_matrix(obs)
    _, relative = feature_matrix(obs, spec=FeatureSpec(relative=True))
    assert relative.shape == (len(candidates), len(FEATURES) + len(RELATIVE))
    np.testing.assert_array_equal(relative[:, : len(FEATURES)], plain)
    ig = plain[:, : len(METRICS)]
    for column in range(len(METRICS)):
        if ig[:, column].max() > 0:
            np.testing.assert_allclose(relative[:, len(FEATURES) + column], ig[:, column] / ig[:, column].max())
    # a subset of candidates is still scaled by the best feasible candidate
    subset = candidates[::3]
    _, partial = feature_matrix(obs, subset, FeatureSpec(relative=True))
    np.testing.assert_allclose(partial, relative[::3])
