"""Models stored by earlier versions of the code still load and act as they did: a learned
policy that kept its feature options as attributes gets them back as one `FeatureSpec`,
and a model that names a module since moved into a subpackage finds its classes there."""

import pickle
import subprocess
import sys

import joblib
import numpy as np
from sklearn.ensemble import RandomForestRegressor

from harness.belief import belief_factory
from harness.belief.features import FeatureSpec, feature_matrix
from harness.contracts.problem import Problem
from harness.episode import Episode
from harness.running.policies import load_model
from harness.spec.config import ProblemSpec
from learners.policy import LearnedPolicy
from oracles.gcb import GCBOracle
from tests.conftest import ROOT, instance_2d

CON = ProblemSpec(kind="hidden_con", T=8, budget=6.0)


def test_a_learned_policy_stored_with_its_options_as_attributes_loads_them_as_a_feature_spec(tmp_path):
    instance = instance_2d("forest", 40, 3, n_rays=61)
    episode = Episode(instance, Problem(CON, instance.distances), True, belief_factory(None))
    episode.step(episode.act(GCBOracle()))
    spec = FeatureSpec("extended", relative=True, motion_penalty=0.25)
    candidates, x = feature_matrix(episode.observation(), spec=spec)
    forest = RandomForestRegressor(n_estimators=5, random_state=0).fit(x, np.arange(len(x), dtype=float))
    new = LearnedPolicy([forest], True, spec)
    old = LearnedPolicy([forest], True)
    del old.feature_spec  # as the code before FeatureSpec stored it
    old.__dict__.update(features="extended", relative_features=True, metrics=(), motion_penalty=0.25)
    joblib.dump(old, tmp_path / "old.joblib")
    loaded = load_model(tmp_path / "old.joblib")
    assert loaded.feature_spec == spec and not hasattr(loaded, "relative_features")
    observation = episode.observation()
    assert loaded.act(observation) == new.act(observation)
    older = LearnedPolicy([forest], True)  # stored before any of the options: their defaults
    del older.feature_spec
    assert pickle.loads(pickle.dumps(older)).feature_spec == FeatureSpec()


def test_a_model_that_names_a_moved_module_loads_in_a_fresh_process(tmp_path):
    text = pickle.dumps(ProblemSpec(kind="hidden_con", T=5, budget=2.0), protocol=0)
    assert b"harness.spec.config" in text
    (tmp_path / "old.pkl").write_bytes(text.replace(b"harness.spec.config", b"harness.config"))
    script = ("import sys; from harness.running.policies import load_model; "
              f"m = load_model({str(tmp_path / 'old.pkl')!r}); print(type(m).__module__, m.T, m.budget)")
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["harness.spec.config", "5", "2.0"]
