"""A trained policy's forests as arrays (`learners.forest.Forest`): the same predictions as
scikit-learn's, bit for bit, at split thresholds and for missing values too; a pickled
policy holds them and acts as the original; a model file loads and predicts without
importing scikit-learn; a model file of scikit-learn forests still loads."""

import pickle
import subprocess
import sys

import joblib
import numpy as np
import pytest
import sklearn.ensemble
import sklearn.linear_model

from harness.belief import belief_factory
from harness.spec.config import ProblemSpec
from harness.episode import run_episode
from harness.contracts.problem import Problem
from learners.aggrevate import RewardAgg
from learners.forest import Forest
from learners.policy import LearnedPolicy
from tests.conftest import ROOT, instance_2d
from tests.learners.test_learners import SMALL_RF, split


def _queries(model, rng, n_features):
    """Random rows, rows at the forest's split thresholds (as float32 rounds them, and one
    step either side), and rows with missing values."""
    random = rng.normal(size=(80, n_features)) * 2
    tree = model.estimators_[0].tree_
    inner = np.flatnonzero(tree.children_left >= 0)[:40]
    at = np.tile(random[:1], (3 * len(inner), 1)).astype(np.float32)
    for k, node in enumerate(inner):
        value = np.float32(tree.threshold[node])
        at[3 * k:3 * k + 3, tree.feature[node]] = [value, np.nextafter(value, np.float32(-np.inf)),
                                                   np.nextafter(value, np.float32(np.inf))]
    missing = random[:20].copy()
    missing[rng.random(missing.shape) < 0.2] = np.nan
    return np.vstack([random, at, missing])


@pytest.mark.parametrize("forest, params", [
    ("RandomForestRegressor", {"n_estimators": 30, "min_samples_leaf": 2}),
    ("RandomForestRegressor", {"n_estimators": 7, "max_depth": 4, "bootstrap": False}),
    ("ExtraTreesRegressor", {"n_estimators": 25}),
])
def test_a_forest_as_arrays_predicts_what_scikit_learn_predicts_bit_for_bit(forest, params):
    rng = np.random.default_rng(11)
    x, y = rng.normal(size=(600, 9)), rng.normal(size=600)
    x[::7, 3] = np.round(x[::7, 3])  # ties: thresholds between repeated values
    model = getattr(sklearn.ensemble, forest)(random_state=2, **params).fit(x, y)
    query = _queries(model, rng, 9)
    arrays = Forest.from_sklearn(model)
    np.testing.assert_array_equal(arrays.predict(query), model.predict(query))
    np.testing.assert_array_equal(arrays.predict(x), model.predict(x))
    assert arrays.predict(query[:0]).shape == (0,)
    with pytest.raises(ValueError, match="infinity"):
        arrays.predict(np.full((1, 9), np.inf))
    with pytest.raises(ValueError, match="9 columns"):
        arrays.predict(np.zeros((2, 8)))


def test_only_single_output_one_thread_forests_are_converted():
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(50, 3)), rng.normal(size=50)
    assert Forest.convertible(sklearn.ensemble.RandomForestRegressor(n_estimators=3).fit(x, y))
    assert not Forest.convertible(sklearn.ensemble.RandomForestRegressor(n_estimators=3))  # not fitted
    assert not Forest.convertible(sklearn.ensemble.RandomForestRegressor(n_estimators=3, n_jobs=2).fit(x, y))
    assert not Forest.convertible(sklearn.ensemble.RandomForestRegressor(n_estimators=3).fit(x, np.c_[y, y]))
    namesake = type("RandomForestRegressor", (), {"n_outputs_": 1, "n_jobs": None, "estimators_": []})
    assert not Forest.convertible(namesake())  # another library's class of that name
    ridge = sklearn.linear_model.Ridge().fit(x, y)
    copy = pickle.loads(pickle.dumps(LearnedPolicy([ridge])))
    assert isinstance(copy.regressors[0], sklearn.linear_model.Ridge)


@pytest.fixture(scope="module")
def trained():
    worlds = [instance_2d("parallel_lines", 25, seed, n_rays=61) for seed in range(3)]
    learner = RewardAgg(iterations=1, rollins=4, regressor_params=SMALL_RF, random_state=4)
    return learner.fit(split(worlds), ProblemSpec(T=4)), worlds


def test_a_pickled_policy_holds_arrays_and_acts_as_the_original(trained):
    learner, worlds = trained
    original = learner.policy_
    copy = pickle.loads(pickle.dumps(original))
    assert isinstance(copy.regressors[0], Forest)
    assert isinstance(original.regressors[0], sklearn.ensemble.RandomForestRegressor)  # the original keeps its own
    assert pickle.loads(pickle.dumps(copy)).regressors[0].value.tobytes() == copy.regressors[0].value.tobytes()
    for world in worlds:
        problem = Problem(ProblemSpec(T=6), world.distances)
        a, b = (run_episode(p, world, problem, 5, belief_factory(None)) for p in (original, copy))
        assert a.nodes == b.nodes and a.rewards == b.rewards


LOAD = """
import sys
import numpy as np
from harness.running.policies import make_policy
policy = make_policy(None, sys.argv[1])
print("SKLEARN", any(name.startswith("sklearn") for name in sys.modules))
print("PREDICTED", policy.regressor_for(0).predict(np.load(sys.argv[2])).tobytes().hex())
"""


def test_a_model_file_loads_and_predicts_without_scikit_learn(trained, tmp_path):
    from harness.running.training import save_model

    learner, _ = trained
    save_model(learner, tmp_path / "model.joblib")
    query = np.random.default_rng(1).random((30, learner.policy_.regressors[0].n_features_in_))
    np.save(tmp_path / "query.npy", query)
    done = subprocess.run([sys.executable, "-c", LOAD, str(tmp_path / "model.joblib"), str(tmp_path / "query.npy")],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert "SKLEARN False" in done.stdout, done.stdout + done.stderr[-2000:]
    assert f"PREDICTED {learner.policy_.regressors[0].predict(query).tobytes().hex()}" in done.stdout


def test_a_model_file_of_scikit_learn_forests_still_loads(trained, tmp_path, monkeypatch):
    from harness.running import policies

    learner, _ = trained
    with monkeypatch.context() as patch:  # as model files were written before forests became arrays
        patch.setattr(LearnedPolicy, "__getstate__", lambda self: dict(self.__dict__))
        joblib.dump(learner.policy_, tmp_path / "old.joblib")
    path = str(tmp_path / "old.joblib")
    loaded = policies.make_policy(None, path)
    assert isinstance(policies._MODELS[path].regressors[0], sklearn.ensemble.RandomForestRegressor)
    query = np.random.default_rng(2).random((10, loaded.regressors[0].n_features_in_))
    np.testing.assert_array_equal(loaded.regressors[0].predict(query), learner.policy_.regressors[0].predict(query))
