"""The imitation learners: estimator contract, FT trains T regressors, the Agg mixture
follows its schedule, validation picks the best iteration, and no test world reaches
training code."""

import os

import numpy as np
import pytest

from harness.spec.config import ProblemSpec
from harness.errors import FairnessError
from harness.contracts.learner import TrainSplit
from learners.aggrevate import QvalAgg, RewardAgg
from learners.forward_training import QvalFT, RewardFT
from learners.policy import LearnedPolicy
from tests.conftest import dataset_2d, instance_2d

SMALL_RF = {"n_estimators": 5, "min_samples_leaf": 3}


@pytest.fixture(scope="module")
def worlds():
    return [instance_2d("parallel_lines", 25, seed, n_rays=61) for seed in range(4)]


def split(worlds):
    return TrainSplit(tuple(worlds), frozenset())


def test_contract_init_only_stores_and_fit_returns_self(worlds):
    learner = RewardAgg(iterations=2, rollins=3, regressor_params=SMALL_RF, random_state=0)
    assert not [a for a in vars(learner) if a.endswith("_")]
    assert learner.fit(split(worlds), ProblemSpec(T=4)) is learner
    assert isinstance(learner.policy_, LearnedPolicy) and learner.policy_.stationary


def test_forward_training_trains_exactly_T_regressors(worlds):
    for cls in (RewardFT, QvalFT):
        learner = cls(rollins=2, q_actions=4, regressor_params=SMALL_RF, random_state=1)
        learner.fit(split(worlds), ProblemSpec(T=5))
        assert len(learner.regressors_) == 5 and len(learner.policy_.regressors) == 5
        assert not learner.policy_.stationary
        assert len({id(r) for r in learner.regressors_}) == 5


@pytest.mark.parametrize("cls", [RewardFT, QvalFT])
def test_forward_training_resumes_its_roll_ins_and_learns_the_same(worlds, cls, monkeypatch):
    """A roll-in to step t continued from the same world's roll-in to an earlier step gives
    the data and forest of roll-ins from step 0 (more roll-ins than worlds: most resume)."""
    from learners import rollins

    def fit(states):
        monkeypatch.setattr(rollins, "PREFIX_BYTES", states)
        rollins._PREFIXES.clear()
        steps = []
        original = rollins.roll_in
        monkeypatch.setattr(rollins, "roll_in", lambda episode, rollin, *a: steps.append(
            rollin.steps - episode.state.t) or original(episode, rollin, *a))
        learner = cls(rollins=6, q_actions=3, regressor_params=SMALL_RF, random_state=2)
        return learner.fit(split(worlds), ProblemSpec(T=6)), sum(steps)

    fresh, stepped = fit(0)
    reused, resumed = fit(2**30)
    assert resumed < stepped / 2  # the reuse happened
    assert [h.get("rows") for h in reused.history_] == [h.get("rows") for h in fresh.history_]
    assert reused.history_[-1]["validation"] == fresh.history_[-1]["validation"]
    x = np.random.default_rng(1).uniform(size=(30, 15))
    for a, b in zip(reused.regressors_, fresh.regressors_):
        np.testing.assert_array_equal(a.predict(x), b.predict(x))


def test_mixture_follows_schedule_and_is_seeded(worlds):
    learner = RewardAgg(iterations=4, rollins=150, alpha=0.4, regressor_params=SMALL_RF, random_state=3)
    assert [learner.beta(i) for i in (1, 2, 3)] == pytest.approx([1.0, 0.6, 0.36])
    learner.fit(split(worlds[:2]), ProblemSpec(T=2))
    for record in learner.history_:
        share = np.mean(record["oracle_rollins"])
        assert abs(share - record["beta"]) < 0.12, record["iteration"]
    assert all(learner.history_[0]["oracle_rollins"])  # beta_1 = 1: the oracle only
    again = RewardAgg(iterations=4, rollins=150, alpha=0.4, regressor_params=SMALL_RF, random_state=3)
    again.fit(split(worlds[:2]), ProblemSpec(T=2))
    assert [h["oracle_rollins"] for h in again.history_] == [h["oracle_rollins"] for h in learner.history_]
    other = RewardAgg(iterations=4, rollins=150, alpha=0.4, regressor_params=SMALL_RF, random_state=4)
    other.fit(split(worlds[:2]), ProblemSpec(T=2))
    assert [h["oracle_rollins"] for h in other.history_] != [h["oracle_rollins"] for h in learner.history_]


def test_validation_picks_the_best_iteration(worlds):
    problem = ProblemSpec(kind="hidden_con", T=4, budget=15.0)
    learner = QvalAgg(iterations=4, rollins=4, q_actions=5, regressor_params=SMALL_RF, random_state=2)
    learner.fit(split(worlds), problem)
    scores = [h["validation"] for h in learner.history_]
    assert learner.best_iteration_ == int(np.argmax(scores)) + 1
    assert learner.policy_ is learner.policies_[learner.best_iteration_ - 1]
    # the selected policy really scores what the history says on the validation world
    assert learner.validate(learner.policy_, worlds[3:], problem) == pytest.approx(max(scores))


def test_train_split_refuses_test_worlds(worlds):
    with pytest.raises(FairnessError, match="test instances"):
        TrainSplit(tuple(worlds), frozenset({worlds[2].key}))
    with pytest.raises(FairnessError):
        TrainSplit((), frozenset())


def test_runner_gives_training_only_train_worlds(write_suite, tmp_path, monkeypatch):
    """A learner plug-in that records what `fit` receives: only the train split's keys."""
    (tmp_path / "spy_learner.py").write_text(
        "import json, os\n"
        "from harness import registry\n"
        "from learners.aggrevate import RewardAgg\n"
        "class Spy(RewardAgg):\n"
        "    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):\n"
        "        with open(os.environ['SPY_OUT'], 'a') as f:\n"
        "            f.write(json.dumps([i.key for i in train]) + '\\n')\n"
        "        return super().fit(train, problem, oracle, belief_spec, progress)\n"
        "registry.register('policy', 'spy_learner', 'spy_learner:Spy', 'records its train keys')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("SPY_OUT", str(tmp_path / "keys.jsonl"))
    import json

    from harness import pipeline
    from harness.running import planning
    from harness.spec.suite import load_suite

    suite = write_suite("""
        name: spy
        seed: 2
        problem: {kind: hidden_unc, T: 3}
        datasets:
          - name: lines
            world: parallel_lines
            dimension: 2
            pose_graph: {kind: uniform, n: 15, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
            sensor: {kind: planar_laser, n_rays: 31}
            train: 3
            test: 2
        policies:
          - id: spy_learner
            params: {iterations: 1, rollins: 2, regressor_params: {n_estimators: 3}}
        plugins: [spy_learner]
    """)
    resolved = load_suite(suite)
    outcome = pipeline.run(resolved, tmp_path / "r", workers=1)
    assert not outcome.failures and outcome.stored == 2
    seen = [json.loads(line) for line in (tmp_path / "keys.jsonl").read_text().splitlines()]
    train_keys = {w.key for w in planning.worlds(resolved, "train")}
    test_keys = {w.key for w in planning.worlds(resolved, "test")}
    assert len(seen) == 1 and set(seen[0]) == train_keys and not set(seen[0]) & test_keys
    # the model is stored and reused: a second run trains nothing
    (tmp_path / "keys.jsonl").unlink()
    pipeline.run(resolved, tmp_path / "r2", cache_dir=tmp_path / "r" / ".cache" / "instances", workers=1)
    assert (tmp_path / "keys.jsonl").exists()  # new results folder: trains again
    (tmp_path / "keys.jsonl").unlink()
    store_dir = tmp_path / "r" / "spy"
    for row in list((store_dir / "models").glob("*.joblib")):
        assert row.stat().st_size > 0
    import sqlite3

    db = sqlite3.connect(store_dir / "episodes.sqlite")
    db.execute("DELETE FROM episodes")
    db.commit()
    db.close()
    pipeline.run(resolved, tmp_path / "r", workers=1)  # episodes re-run, model reused
    assert not (tmp_path / "keys.jsonl").exists()


@pytest.mark.slow
def test_training_is_identical_on_a_process_pool(worlds, tmp_path):
    """Roll-ins as distributable units: the same data and model in-process and on 2 workers."""
    from harness.running.executors import LocalExecutor
    from harness.sensing.instance import build_instance
    from harness.running.training import InstanceHandle

    ds = dataset_2d("parallel_lines", 25, n_rays=61)
    instances = tuple(build_instance(ds, seed, tmp_path) for seed in range(4))
    handles = tuple(InstanceHandle(ds, seed, inst.key, str(tmp_path)) for seed, inst in zip(range(4), instances))
    params = dict(iterations=3, rollins=6, regressor_params=SMALL_RF, random_state=9)
    serial = RewardAgg(**params).fit(TrainSplit(instances, frozenset()), ProblemSpec(T=4))
    with LocalExecutor(2) as executor:
        pooled_split = TrainSplit(instances, frozenset(), handles=handles,
                                  map=lambda fn, args: list(executor.run(fn, args)))
        pooled = RewardAgg(**params).fit(pooled_split, ProblemSpec(T=4))
    assert [h["rows"] for h in pooled.history_] == [h["rows"] for h in serial.history_]
    assert [h["validation"] for h in pooled.history_] == [h["validation"] for h in serial.history_]
    for key in ("travel_half", "spearman", "regret"):  # the validation episodes ran on the workers
        assert [h[key] for h in pooled.history_] == [h[key] for h in serial.history_]
    assert pooled.diagnostics_ == serial.diagnostics_
    x = np.random.default_rng(0).uniform(size=(20, 15))
    np.testing.assert_array_equal(pooled.policy_.regressors[0].predict(x), serial.policy_.regressors[0].predict(x))
    # its forests grew in threads while the workers waited, and are stored as the suite left
    # them (n_jobs unset: the fast prediction path reads that)
    assert pooled._threads == len(os.sched_getaffinity(0))
    assert all(r.n_jobs is None for r in pooled.policy_.regressors)


@pytest.mark.parametrize("forest", ["RandomForestRegressor", "ExtraTreesRegressor"])
def test_the_fast_forest_prediction_equals_predict(forest):
    import sklearn.ensemble

    from learners.policy import predict

    rng = np.random.default_rng(3)
    x, y = rng.normal(size=(300, 15)), rng.normal(size=300)
    model = getattr(sklearn.ensemble, forest)(n_estimators=12, min_samples_leaf=3, random_state=0).fit(x, y)
    query = rng.normal(size=(57, 15)) * 3
    np.testing.assert_array_equal(predict(model, query), model.predict(query))


def test_agg_aggregates_every_iteration_and_refits_on_all_rows(worlds):
    """DAgger's dataset grows: iteration i's regressor is fit on the rows of iterations 1..i."""
    learner = RewardAgg(iterations=4, rollins=5, regressor_params=SMALL_RF, random_state=5)
    learner.fit(split(worlds), ProblemSpec(T=4))
    new = [h["new_rows"] for h in learner.history_]
    assert all(n > 0 for n in new)
    assert [h["rows"] for h in learner.history_] == list(np.cumsum(new))
    for record, policy in zip(learner.history_, learner.policies_):
        forest = policy.regressors[0]
        # with bootstrap each tree is fit on as many (weighted) samples as there are rows
        assert forest.estimators_[0].tree_.weighted_n_node_samples[0] == record["rows"]


def test_rollins_reach_every_step_of_the_horizon(worlds):
    """t ~ U over the horizon's decision steps, not always the start."""
    horizon = 5
    learner = RewardAgg(iterations=2, rollins=120, regressor_params=SMALL_RF, random_state=6)
    learner.fit(split(worlds), ProblemSpec(T=horizon))
    steps = np.concatenate([h["rollin_steps"] for h in learner.history_])
    counts = np.bincount(steps, minlength=horizon)
    assert len(counts) == horizon and counts.min() > 0.5 * len(steps) / horizon


def test_the_last_step_has_no_reward_to_go():
    """With one step left, GCB's Q is the one-step reward: planning one step too many would add more."""
    from harness.contracts.policy import GroundTruth
    from harness.contracts.problem import Problem, State
    from oracles.gcb import q_values
    from oracles.greedy import GreedyOracle
    from tests.oracles.test_gcb import random_coverage

    rng = np.random.default_rng(4)
    for budget in (None, 25.0):
        bits, distances = random_coverage(rng, n=8)
        kind = "known_unc" if budget is None else "known_con"
        problem = Problem(ProblemSpec(kind=kind, T=3, budget=budget), distances)
        world = GroundTruth(bits, bits[0].copy(), 60, State(visited=[0]), problem)
        actions = np.arange(1, 8)
        np.testing.assert_array_equal(q_values(world, 0, [0], 0.0, 1, actions), GreedyOracle.q_values(world, actions))
        assert np.any(q_values(world, 0, [0], 0.0, 2, actions) > GreedyOracle.q_values(world, actions))


def test_kept_roll_in_states_stay_within_their_bytes_least_recently_used_first(worlds, monkeypatch):
    from harness.belief import belief_factory
    from harness.episode import Episode
    from harness.contracts.problem import Problem
    from learners import rollins

    monkeypatch.setattr(rollins, "_PREFIXES", rollins.OrderedDict())
    episodes = [Episode(w, Problem(ProblemSpec(T=4), w.distances), True, belief_factory(None)) for w in worlds[:3]]
    rollins.keep(("a", 0), episodes[0])
    size = rollins._PREFIXES[("a", 0)][1]
    assert size > episodes[0].belief.log_odds.nbytes
    monkeypatch.setattr(rollins, "PREFIX_BYTES", 2 * size + size // 2)
    rollins.keep(("a", 1), episodes[1])
    assert rollins.resumed(("a", 0), 3) is not None  # now the most recently used
    rollins.keep(("a", 2), episodes[2])
    assert list(rollins._PREFIXES) == [("a", 0), ("a", 2)]
    assert rollins.resumed(("a", 2), 3).state.t == 0 and rollins.resumed(("b", 2), 3) is None
