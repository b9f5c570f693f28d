"""Metric plug-ins: summed in the same walk as the built-in six (which stay bit for bit
what the plain kernel gives), over the same voxels with the right arguments, kept equal to
a fresh evaluation step after step (also when a metric reads around its voxel), usable as
a heuristic id and as learner feature columns (which change the model's hash)."""

import sys

import numpy as np
import pytest
from numba import njit

from harness import registry
from harness.belief import belief_factory
from harness.belief.features import FeatureSpec, feature_matrix, feature_names
from harness.belief.metrics import dilate
from harness.spec.config import ProblemSpec
from harness.episode import Episode
from harness.errors import HarnessError
from harness.contracts.metric import Metric
from harness.contracts.problem import Problem
from tests.conftest import ROOT, TINY_SUITE, instance_2d


@njit(inline="always")
def _unknown_entropy(p, h, unknown, visibility, table, c, i, j, k, shape, occupied_above):
    return visibility * h if unknown else 0.0


@njit(inline="always")
def _entropy(p, h, unknown, visibility, table, c, i, j, k, shape, occupied_above):
    return h


@njit(inline="always")
def _occupied_here(p, h, unknown, visibility, table, c, i, j, k, shape, occupied_above):
    return 1.0 if table[c, 0] > occupied_above else 0.0


AS_UNOBSERVED_ENTROPY = Metric(_unknown_entropy, description="unobserved_entropy again")
AS_AVERAGE_ENTROPY = Metric(_entropy, reduce="mean", description="average_entropy again")
ENDS_OCCUPIED = Metric(_occupied_here, description="rays ending on an occupied voxel")
TEST_METRICS = {"t_unobserved_entropy": "AS_UNOBSERVED_ENTROPY", "t_average_entropy": "AS_AVERAGE_ENTROPY",
                "t_ends_occupied": "ENDS_OCCUPIED"}


@pytest.fixture
def metrics(monkeypatch):
    """Register the test metrics (and the proximity example) for one test only; small pose
    graphs use the incremental index here too (by default they walk every ray again)."""
    from harness.belief import occupancy

    monkeypatch.setattr(occupancy, "INDEX_MIN_RAYS", 0)
    sys.path.insert(0, str(ROOT / "examples"))
    before = {kind: dict(entries) for kind, entries in registry._REGISTRY.items()}
    for name, attr in TEST_METRICS.items():
        registry.register("metric", name, f"{__name__}:{attr}", name)
    import proximity  # noqa: F401  (registers proximity_count)

    registry.register("metric", "proximity_count", "proximity:PROXIMITY_COUNT", "proximity")
    yield
    for kind, entries in before.items():
        registry._REGISTRY[kind].clear()
        registry._REGISTRY[kind].update(entries)
    sys.path.remove(str(ROOT / "examples"))


def _episode(steps=(5, 9, 14), n=40, seed=3):
    instance = instance_2d("parallel_lines", n, seed)
    episode = Episode(instance, Problem(ProblemSpec(T=10), instance.distances), True, belief_factory(None))
    for node in steps:
        episode.step(node)
    return episode


def _fresh(episode):
    """A new belief with the same probabilities, never evaluated: every ray walked afresh."""
    belief = belief_factory(None)(episode.instance)
    belief.set_probabilities(episode.belief.prob, episode.belief.known)
    return belief


def test_plugins_equal_the_builtins_they_restate_and_leave_them_bit_identical(metrics):
    episode = _episode()
    nodes = np.flatnonzero(episode.problem.feasible(episode.state))
    plain = episode.belief.ig_nodes(nodes).copy()
    values = episode.belief.metric_values(nodes, ["t_unobserved_entropy", "t_average_entropy", "t_ends_occupied",
                                                  "unobserved_entropy", "average_entropy"])
    assert np.array_equal(values[:, 0], values[:, 3])  # same voxels, same visibility, same order of sums
    assert np.array_equal(values[:, 1], values[:, 4])  # "mean": divided by the voxels read
    assert np.array_equal(episode.belief.ig_nodes(nodes), plain)
    # the walk includes the first occupied voxel and stops there: at most one per ray
    rays = episode.belief.node_rays.n_dirs
    assert (values[:, 2] <= rays).all() and values[:, 2].sum() > 0


def test_incremental_evaluation_stays_fresh_with_a_metric_that_reads_around(metrics):
    instance = instance_2d("parallel_lines", 40, 4)
    episode = Episode(instance, Problem(ProblemSpec(T=10), instance.distances), True, belief_factory(None))
    names = ["proximity_count", "rear_side_voxel"]
    for node in (7, 12, 3, 30, 21):
        nodes = np.flatnonzero(episode.problem.feasible(episode.state))
        incremental = episode.belief.metric_values(nodes, names)
        assert np.array_equal(incremental, _fresh(episode).metric_values(nodes, names))
        episode.step(node)
    assert incremental[:, 0].sum() > 0


def test_dilate():
    shape = (5, 4, 3)
    cell = np.ravel_multi_index((2, 1, 0), shape)
    near = dilate(np.array([cell]), shape, 1)
    ijk = np.stack(np.unravel_index(near, shape), axis=1)
    assert len(near) == 3 * 3 * 2 and (np.abs(ijk - [2, 1, 0]).max(axis=1) <= 1).all()


def test_feature_columns_and_heuristic_id(metrics):
    episode = _episode()
    obs = episode.observation()
    candidates, features = feature_matrix(obs, spec=FeatureSpec(metrics=("proximity_count",)))
    assert features.shape[1] == len(feature_names(FeatureSpec(metrics=("proximity_count",)))) == 16
    assert np.array_equal(features[:, -1], obs.belief.metric_values(candidates, ["proximity_count"])[:, 0])
    heuristic = registry.resolve("policy", "proximity_count")(**{})
    heuristic.reset(np.random.default_rng(0), episode.graph, episode.problem)
    assert heuristic.act(obs) == int(candidates[np.argmax(features[:, -1])])


def test_model_hash_includes_the_metrics_and_bad_ids_are_one_line(metrics, write_suite):
    from harness.running.planning import trainings
    from harness.spec.suite import load_suite

    base = TINY_SUITE.replace("    test: 2\n", "    train: 1\n    test: 2\n")
    learner = "  - id: reward_agg\n    params: {iterations: 1, rollins: 2%s}\n"
    keys = [t.key for _, t in sorted(trainings(load_suite(write_suite(base + learner % ""))).items())]
    other = [t.key for _, t in sorted(trainings(load_suite(write_suite(
        base + learner % ", metrics: [proximity_count]"))).items())]
    assert keys and set(keys).isdisjoint(other)
    with pytest.raises(HarnessError, match=r"policies\[2\]\.params\.metrics.*proximity_cont"):
        load_suite(write_suite(base + learner % ", metrics: [proximity_cont]"))


def test_metric_declaration_errors():
    with pytest.raises(ValueError, match="numba.njit function"):
        Metric(lambda *a: 0.0)
    with pytest.raises(ValueError, match="reduce must be"):
        Metric(_entropy, reduce="max")
