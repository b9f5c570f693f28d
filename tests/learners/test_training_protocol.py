"""The learners' training options: each state's labels turned into targets, the oracle's own
action among the labelled ones, roll-ins that give a state, the per-step mixture, the
extended features' budget arithmetic, the diagnostics, and the first protocol's values
leaving no trace in dumps."""

import numpy as np
import pytest

from harness.belief import belief_factory
from harness.belief.features import EXTENDED, FeatureSpec, feature_matrix
from harness.spec.config import ProblemSpec
from harness.episode import Episode
from harness.contracts.learner import TrainSplit
from harness.contracts.policy import Policy
from harness.contracts.problem import Problem
from harness.seeding import generator
from heuristics.information_gain import AverageEntropy, RearSideVoxel
from learners.aggrevate import QvalAgg, RewardAgg
from learners.base import LearnerParams
from learners.diagnostics import ranking_scores, state_share
from learners.policy import LearnedPolicy
from learners.rollins import Labelling, Rollin, labelled_actions, roll_in, rollin_task, targets
from oracles.gcb import GCBOracle
from oracles.greedy import GreedyOracle
from tests.conftest import instance_2d

SMALL_RF = {"n_estimators": 5, "min_samples_leaf": 3}
CON = ProblemSpec(kind="hidden_con", T=12, budget=6.0)


@pytest.fixture(scope="module")
def worlds():
    return [instance_2d("forest", 40, seed, n_rays=61) for seed in range(4)]


def start(instance, spec=CON, steps=0, policy=None):
    episode = Episode(instance, Problem(spec, instance.distances), True, belief_factory(None))
    policy = policy or GCBOracle()
    for _ in range(steps):
        episode.step(episode.act(policy))
    return episode


class Recorder:
    """A regressor that remembers the targets it was fit on (and predicts 0)."""

    seen = []

    def __init__(self, **kwargs):
        pass

    def fit(self, x, y):
        Recorder.seen.append(np.array(y))
        return self

    def predict(self, x):
        return np.zeros(len(x))


def test_targets_remove_the_state_level_and_keep_the_order():
    y = np.array([0.5, 0.7, 0.6])
    np.testing.assert_allclose(targets(y, "absolute"), y)
    np.testing.assert_allclose(targets(y, "advantage"), [-0.1, 0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(targets(y, "regret"), [-0.2, 0.0, -0.1], atol=1e-12)
    np.testing.assert_allclose(targets(y, "rank"), [0.0, 1.0, 0.5])
    np.testing.assert_allclose(targets([0.3], "rank"), [0.5])
    with pytest.raises(ValueError, match="unknown label"):
        targets(y, "bogus")


def test_the_regressor_is_fit_on_each_states_own_baseline():
    """Two states whose labels differ by a constant: with `advantage` their targets are
    identical (the baseline is per state, not the pooled mean)."""
    learner = QvalAgg(label="advantage", regressor="tests.learners.test_training_protocol:Recorder",
                      regressor_params={})
    Recorder.seen.clear()
    learner._fit_regressor([np.zeros((3, 2)), np.zeros((3, 2))], [np.array([1.0, 2.0, 3.0]),
                                                                   np.array([11.0, 12.0, 13.0])], 0)
    np.testing.assert_allclose(Recorder.seen[-1], [-1, 0, 1, -1, 0, 1])


def test_stratified_labels_hold_the_oracles_action_the_best_and_the_nearest(worlds):
    episode = start(worlds[0], steps=2)
    obs = episode.observation()
    feasible = np.flatnonzero(obs.feasible)
    assert len(feasible) > 10
    how = Labelling(target="qval", q_actions=7, actions="stratified")
    chosen = labelled_actions(episode, GCBOracle(), generator(1), how)
    assert len(chosen) == 7 and len(set(chosen)) == 7 and set(chosen) <= set(feasible)
    assert episode.act(GCBOracle()) in chosen
    nearest = feasible[np.argmin(obs.graph.distances[obs.current, feasible])]
    assert nearest in chosen
    uniform = labelled_actions(episode, GCBOracle(), generator(1), Labelling(target="qval", q_actions=7))
    assert len(uniform) == 7
    everything = labelled_actions(episode, GCBOracle(), generator(1), Labelling(target="qval", actions="all"))
    np.testing.assert_array_equal(everything, feasible)


def test_the_oracles_action_is_always_labelled(worlds):
    """Over many states and seeds: without the oracle's action first, some draw misses it."""
    oracle = GCBOracle()
    how = Labelling(target="qval", q_actions=3, actions="stratified")
    for seed, world in enumerate(worlds):
        for steps in (0, 1, 3):
            episode = start(world, steps=steps)
            if episode.done or episode.observation().feasible.sum() <= 3:
                continue
            assert episode.act(oracle) in labelled_actions(episode, oracle, generator(seed), how)


def test_reached_rollins_always_give_a_state_spread_over_the_reached_steps(worlds):
    """A short budget ends episodes early: `drawn` loses the roll-ins drawn past the end,
    `reached` labels one state each, its step uniform over the states the roll-in reaches."""
    spec = ProblemSpec(kind="hidden_con", T=12, budget=3.0)
    oracle = GCBOracle()
    full = start(worlds[1], spec)
    while not full.done:
        full.step(full.act(oracle))
    length = full.state.t  # the oracle's roll-in reaches states t = 0..length-1
    assert 2 <= length < 12
    steps = {"drawn": [], "reached": []}
    for rule in steps:
        how = Labelling(target="qval", q_actions=3, rollin_step=rule)
        for j in range(120):
            drawn = int(generator(j).integers(12))
            _, x, _, (reached, t) = rollin_task(worlds[1], spec, Rollin(j, 1, drawn, True, 1000 + j), oracle,
                                                oracle, how)
            steps[rule].append(t)
            if rule == "reached":
                assert x is not None and reached == length
    assert sum(t is None for t in steps["drawn"]) > 40
    counts = np.bincount(steps["reached"], minlength=length)
    assert len(counts) == length and counts.min() > 0.4 * 120 / length


def test_a_reached_state_is_the_state_the_rollin_passed_through(worlds):
    """The kept snapshot is the episode at its step: same visited nodes, coverage and belief
    as a fresh roll-in stopped there (the snapshot is not changed by the steps after it)."""
    oracle = GCBOracle()
    how = Labelling(target="qval", rollin_step="reached")
    episode = start(worlds[2])
    kept, _ = roll_in(episode, Rollin(0, 2, 0, True, 77), oracle, oracle, episode.problem, generator(77), how)
    fresh = start(worlds[2], steps=kept.state.t)
    assert kept.state.visited == fresh.state.visited and kept.state.travel == pytest.approx(fresh.state.travel)
    np.testing.assert_array_equal(kept.covered, fresh.covered)
    np.testing.assert_array_equal(kept.belief.log_odds, fresh.belief.log_odds)
    candidates = np.flatnonzero(kept.observation().feasible)
    np.testing.assert_array_equal(kept.belief.ig_nodes(candidates), fresh.belief.ig_nodes(candidates))


class Counting(Policy):
    """A non-clairvoyant policy that counts its turns (nearest feasible node)."""

    needs_belief = True

    def __init__(self):
        self.params, self.turns = None, 0

    def act(self, obs, world=None):
        self.turns += 1
        feasible = np.flatnonzero(obs.feasible)
        return int(feasible[np.argmin(obs.graph.distances[obs.current, feasible])])


class CountingOracle(GCBOracle):
    turns = 0

    def act(self, obs, world=None):
        CountingOracle.turns += 1
        return super().act(obs, world)


def test_the_per_step_mixture_hands_steps_to_both(worlds):
    spec = ProblemSpec(kind="hidden_unc", T=10)
    learner, oracle = Counting(), CountingOracle()
    CountingOracle.turns = 0
    how = Labelling(target="reward", rollin_step="reached", mixture="step")
    for j in range(6):
        episode = start(worlds[0], spec)
        roll_in(episode, Rollin(j, 0, 0, False, 50 + j, beta=0.5), learner, oracle, episode.problem,
                generator(50 + j), how)
    total = learner.turns + CountingOracle.turns
    assert total == 6 * 10 and 0.3 < learner.turns / total < 0.7
    learner.turns, CountingOracle.turns = 0, 0
    per_rollin = Labelling(target="reward", rollin_step="reached", mixture="rollin")
    episode = start(worlds[0], spec)
    roll_in(episode, Rollin(0, 0, 0, False, 50, beta=0.5), learner, oracle, episode.problem, generator(50),
            per_rollin)
    assert learner.turns == 10 and CountingOracle.turns == 0


def test_extended_features_budget_arithmetic_by_hand(worlds):
    episode = start(worlds[3], steps=2)
    obs = episode.observation()
    candidates, x = feature_matrix(obs, spec=FeatureSpec("extended"))
    names = FeatureSpec("extended").names()
    assert x.shape == (len(candidates), len(names)) and len(names) == 15 + len(EXTENDED)
    column = {name: x[:, names.index(name)] for name in EXTENDED}
    d = obs.graph.distances[obs.current, candidates]
    left = CON.budget - obs.travel
    np.testing.assert_allclose(column["distance"], d)
    np.testing.assert_allclose(column["distance_over_budget_left"], d / left)
    np.testing.assert_allclose(column["budget_left_after"], np.maximum(left - d, 0) / CON.budget)
    n = len(obs.graph.distances)
    for i, a in enumerate(candidates[:5]):
        reachable = [u for u in range(n) if u not in obs.visited and u != a
                     and obs.graph.distances[a, u] <= left - d[i] + 1e-9]
        assert column["reachable_after"][i] == pytest.approx(len(reachable) / (n - 1))
    np.testing.assert_allclose(column["distance_share"], d / d.sum())


def test_the_extended_features_hold_each_heuristics_own_score(worlds):
    """The heuristic scores are the heuristics' own: their argmax is the heuristic's action,
    so a learner can at least represent the best heuristic."""
    for steps in (0, 1, 2):
        episode = start(worlds[1], steps=steps)
        obs = episode.observation()
        candidates, x = feature_matrix(obs, spec=FeatureSpec("extended"))
        assert len(candidates) > 1
        names = FeatureSpec("extended").names()
        for cls in (AverageEntropy, RearSideVoxel):
            heuristic = cls()
            heuristic.reset(generator(0), episode.graph, episode.problem)
            column = x[:, names.index(f"{cls.metric}_score")]
            np.testing.assert_allclose(column, heuristic.scores(obs, candidates), atol=1e-12)
            assert candidates[int(np.argmax(column))] == heuristic.act(obs)


def test_diagnostics_by_hand():
    states = [(None, np.array([1.0, 3.0]), 0), (None, np.array([5.0, 7.0]), 0)]
    # pooled mean 4, total variance (9 + 1 + 1 + 9) / 4 = 5, between-state (4 + 4) / 2 = 4
    assert state_share(states) == pytest.approx(0.8)

    class Exact:
        def predict(self, x):
            return x[:, 0]

    features = np.array([[0.1], [0.9], [0.5]])
    policy = LearnedPolicy([Exact()])
    good = ranking_scores(policy, [(features, np.array([1.0, 9.0, 5.0]), 0)])
    assert good == {"spearman": pytest.approx(1.0), "regret": 0.0}
    bad = ranking_scores(policy, [(features, np.array([9.0, 1.0, 5.0]), 0)])
    assert bad["spearman"] == pytest.approx(-1.0) and bad["regret"] == pytest.approx(8.0)


def test_training_records_the_diagnostics(worlds):
    learner = QvalAgg(iterations=2, rollins=4, q_actions=4, diagnostics=3, regressor_params=SMALL_RF,
                      random_state=0, label="advantage", actions="stratified", rollin_step="reached",
                      features="extended")
    learner.fit(TrainSplit(tuple(worlds), frozenset()), CON)
    assert learner.diagnostics_["states"] >= 1 and 0 <= learner.diagnostics_["state_share"] <= 1
    for record in learner.history_:
        assert {"spearman", "regret", "travel_half"} <= set(record)
        assert record["states"] == 4 * record["iteration"]  # every roll-in gave a state
    assert learner.policy_.feature_spec == FeatureSpec("extended")
    quiet = RewardAgg(iterations=1, rollins=2, diagnostics=0, regressor_params=SMALL_RF, random_state=0)
    quiet.fit(TrainSplit(tuple(worlds), frozenset()), ProblemSpec(T=4))
    assert "spearman" not in quiet.history_[0] and quiet.diagnostics_ == {}


def test_the_first_protocols_values_leave_no_trace_in_dumps():
    legacy = LearnerParams(label="absolute", actions="uniform", rollin_step="drawn", mixture="rollin",
                           features="paper")
    dumped = legacy.model_dump(mode="json")
    assert not {"label", "actions", "rollin_step", "mixture", "features", "motion_penalty"} & set(dumped)
    changed = LearnerParams(label="rank", features="extended", **{"lambda": 0.25}).model_dump(mode="json")
    assert changed["label"] == "rank" and changed["features"] == "extended" and changed["motion_penalty"] == 0.25


def test_a_suite_that_spells_out_the_first_protocol_trains_with_it(write_suite):
    """Where a learner's own default differs from the first protocol (reward_agg's label,
    qval_agg's four options), the spelled-out values survive the suite's resolution, which
    the harness rebuilds the learner from, and give the model a key of its own."""
    from harness import registry
    from harness.running.planning import make_plan
    from harness.spec.suite import load_suite

    first = "{label: absolute, actions: uniform, rollin_step: drawn, features: paper}"
    resolved = load_suite(write_suite(f"""
        name: protocols
        seed: 1
        problem: {{kind: hidden_unc, T: 3}}
        datasets:
          - {{name: lines, world: parallel_lines, dimension: 2, train: 4, test: 1}}
        policies:
          - {{id: reward_agg, name: reward_first, params: {first}}}
          - {{id: reward_agg}}
          - {{id: qval_agg, name: qval_first, params: {first}}}
          - {{id: qval_agg}}
        """))
    built = [registry.resolve("policy", p.id)(**p.params).params for p in resolved.policies]
    for params in (built[0], built[2]):
        assert (params.label, params.actions, params.rollin_step, params.features) == \
            ("absolute", "uniform", "drawn", "paper")
    assert built[1].label == "advantage" and built[3].label == "pairwise" and built[3].features == "extended"
    keys = {resolved.policies[t.policy_index].label: t.key for t in make_plan(resolved).trainings.values()}
    assert len(set(keys.values())) == 4


def test_stratified_labels_are_k_distinct_actions_for_every_k(worlds):
    """The quotas never overfill: k (or every feasible action) distinct labelled actions,
    the oracle's among them, for small k too."""
    episode = start(worlds[0], steps=1)
    feasible = np.flatnonzero(episode.observation().feasible)
    oracle_action = episode.act(GCBOracle())
    for k in range(1, 12):
        chosen = labelled_actions(episode, GCBOracle(), generator(k), Labelling(target="qval", q_actions=k,
                                                                                 actions="stratified"))
        assert len(chosen) == len(set(chosen)) == min(k, len(feasible)), k
        assert oracle_action in chosen
