"""Learning to rank by the pairwise reduction (`label: pairwise`): each state's pairs, their
signs and weights, both orders, the Borda count at a step, and a training that learns it."""

import numpy as np
import pytest

from harness.contracts.learner import TrainSplit
from harness.spec.config import ProblemSpec
from learners.aggrevate import QvalAgg
from learners.base import LearnerParams
from learners.pairwise import borda, PAIRS_PER_ACTION, pair_rows, state_pairs, training_set
from learners.policy import LearnedPolicy
from tests.conftest import instance_2d


def test_a_states_pairs_leave_out_ties_and_keep_every_other_pair():
    first, second = state_pairs(np.array([0.5, 0.5, 0.9]), seed=0)
    assert sorted(zip(first.tolist(), second.tolist())) == [(0, 2), (1, 2)]  # (0, 1) is a tie


def test_many_actions_give_at_most_the_cap_of_distinct_pairs_drawn_by_the_seed():
    labels = np.arange(30.0)
    first, second = state_pairs(labels, seed=3)
    assert len(first) == PAIRS_PER_ACTION * 30 and np.all(first < second)
    assert len(set(zip(first.tolist(), second.tolist()))) == len(first)
    again = state_pairs(labels, seed=3)
    other = state_pairs(labels, seed=4)
    assert np.array_equal(first, again[0]) and not np.array_equal(first, other[0])


def test_every_pair_is_given_in_both_orders_signed_and_weighted_by_the_gap():
    x = np.array([[1.0, 0.0], [0.0, 2.0]])
    rows, signs, weights = training_set([x], [np.array([0.2, 0.5])], seed=0)
    # the pair (0, 1): action 1 is worth 0.3 more
    np.testing.assert_allclose(rows, [[1.0, -2.0, 0.5, 1.0], [-1.0, 2.0, 0.5, 1.0]])
    np.testing.assert_allclose(signs, [-1.0, 1.0])
    np.testing.assert_allclose(weights, [0.3, 0.3])
    with pytest.raises(ValueError, match="nothing to rank"):
        training_set([x], [np.array([0.4, 0.4])], seed=0)


def test_pair_rows_change_the_difference_and_keep_the_mean_when_swapped():
    x = np.random.default_rng(0).random((4, 3))
    ab, ba = pair_rows(x, np.array([0, 2]), np.array([1, 3])), pair_rows(x, np.array([1, 3]), np.array([0, 2]))
    np.testing.assert_allclose(ab[:, :3], -ba[:, :3])
    np.testing.assert_allclose(ab[:, 3:], ba[:, 3:])


def test_borda_counts_the_wins_of_each_candidate():
    """A comparator that prefers the larger first feature ranks the candidates by it, and a
    learned asymmetry (f(i, j) != -f(j, i)) cancels: the count is antisymmetrised."""
    x = np.array([[0.3], [0.9], [0.1], [0.5]])
    wins = borda(lambda rows: np.sign(rows[:, 0]) + 0.25, x)  # the constant is the asymmetry
    np.testing.assert_allclose(wins, [-1.0, 3.0, -3.0, 1.0])
    assert borda(lambda rows: rows[:, 0], x[:1]).tolist() == [0.0]


def test_the_learned_policy_ranks_by_wins_not_by_a_pointwise_prediction():
    class Comparator:
        def predict(self, rows):
            return np.sign(rows[:, 0])  # the first candidate of a pair wins when its feature is larger

    x = np.array([[0.3], [0.9], [0.1]])
    policy = LearnedPolicy([Comparator()], pairwise=True)
    np.testing.assert_allclose(policy.scores(x, 0), [0.0, 2.0, -2.0])
    pointwise = LearnedPolicy([Comparator()])
    np.testing.assert_allclose(pointwise.scores(x, 0), [1.0, 1.0, 1.0])  # the pointwise reading


def test_pairwise_needs_a_regressor_that_takes_weights():
    with pytest.raises(ValueError, match="takes no sample_weight"):
        LearnerParams(label="pairwise", regressor="sklearn.neighbors:KNeighborsRegressor", regressor_params={})
    LearnerParams(label="pairwise")  # the forest takes them


def test_a_pairwise_learner_trains_and_ranks_its_validation_states():
    worlds = [instance_2d("forest", 40, seed, n_rays=61) for seed in range(4)]
    problem = ProblemSpec(kind="hidden_con", T=10, budget=6.0)
    learner = QvalAgg(iterations=2, rollins=6, q_actions=6, diagnostics=3, label="pairwise", random_state=0,
                      regressor_params={"n_estimators": 10, "min_samples_leaf": 2})
    learner.fit(TrainSplit(tuple(worlds), frozenset()), problem)
    policy = learner.policy_
    assert policy.pairwise and policy.regressors[0].n_features_in_ == 2 * len(policy.feature_spec.names())
    # the model ranks the diagnostic states better than chance (their labels are the GCB oracle's)
    assert np.nanmean([h["spearman"] for h in learner.history_]) > 0.2


def test_a_regressor_and_its_parameters_are_checked_unless_they_are_the_default_forests():
    import sys

    from learners.base import DEFAULT_REGRESSOR, DEFAULT_REGRESSOR_PARAMS

    assert LearnerParams().regressor == DEFAULT_REGRESSOR
    with pytest.raises(ValueError, match="does not take these parameters"):
        LearnerParams(regressor_params={**DEFAULT_REGRESSOR_PARAMS, "n_estimators": -1})
    with pytest.raises(ValueError, match="does not take these parameters"):
        LearnerParams(regressor_params={"no_such_option": 1})
    with pytest.raises(ValueError, match="not a class with fit and predict"):
        LearnerParams(regressor="numpy:ndarray", regressor_params={})
    assert "sklearn" in sys.modules  # the checks above built the forest


def test_the_memory_estimate_counts_a_pairwise_learners_pairs(tmp_path):
    """A pairwise learner's training set holds each of a state's kept pairs in both orders,
    each row two feature rows wide: the suite's memory estimate counts them, so a setting
    whose pointwise rows fit and whose pairs do not is refused before anything runs."""
    from harness.errors import ConfigError
    from harness.spec.memory import check_memory, learner_needs
    from harness.spec.suite import load_suite

    k = 40
    pointwise = {"iterations": 2, "rollins": 10_000, "q_actions": k, "label": "rank"}
    pairwise = dict(pointwise, label="pairwise")
    pairs = min(k * (k - 1) // 2, PAIRS_PER_ACTION * k)
    assert QvalAgg.rows_per_state(pointwise, k) == (k, 1) and QvalAgg.rows_per_state(pairwise, k) == (2 * pairs, 2)
    (small,), (large,) = (learner_needs(p, rows_per_state=QvalAgg.rows_per_state) for p in (pointwise, pairwise))
    assert large[1] == small[1] * (2 * pairs * 2) // k
    suites = {}
    for label in ("rank", "pairwise"):
        (tmp_path / f"{label}.yaml").write_text(f"""
name: {label}
seed: 1
problem: {{kind: hidden_con, T: 3, budget: 5.0}}
datasets:
  - {{name: lines, world: parallel_lines, dimension: 2, train: 2, test: 1}}
policies:
  - {{id: qval_agg, params: {{iterations: 2, rollins: 10000, q_actions: {k}, label: {label}}}}}
limits: {{check_memory: false}}
""")
        suites[label] = load_suite(tmp_path / f"{label}.yaml")
    limit = (small[1] + large[1]) // 2
    check_memory(suites["rank"], {}, limit)
    with pytest.raises(ConfigError, match=r"policies\[0\]\.params: training would need .*feature rows a state"):
        check_memory(suites["pairwise"], {}, limit)
