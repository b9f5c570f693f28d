"""scripts/claims.py picks a claim's opponent on the train split where it can: the
heuristic of best validation score when every heuristic that ran has one, else the one of
best test mean, and says which."""

import importlib.util
import json

from tests.conftest import ROOT


def _claims():
    spec = importlib.util.spec_from_file_location("claims", ROOT / "scripts" / "claims.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _dataset(claims, validation):
    data = claims.Dataset(test_best={0: 0.9, 1: 0.8}, valid_best={0: 0.5, 1: 0.6})
    data.validation = validation
    return data


def test_the_best_heuristic_is_chosen_on_validation_where_every_heuristic_has_a_score():
    claims = _claims()
    members = ["test_best", "valid_best"]
    tuned = _dataset(claims, {"test_best": 0.70, "valid_best": 0.75})
    assert claims.best(tuned, members) == "valid_best"
    assert claims.chosen_on(tuned, members) == "validation"
    partly = _dataset(claims, {"valid_best": 0.75})  # one heuristic without a validation score
    assert claims.best(partly, members) == "test_best"
    assert claims.chosen_on(partly, members) == "test mean"


def test_validation_scores_are_read_per_dataset_and_policy_from_the_manifest(tmp_path):
    claims = _claims()
    history = [{"iteration": 1, "validation": 0.4}, {"iteration": 2, "validation": 0.6}]
    training = {"h@lines": {"best_iteration": 2, "history": history},
                "q@lines": {"best_iteration": 1, "history": history},
                "q@lines#1": {"best_iteration": 2, "history": history}}
    (tmp_path / "manifest.json").write_text(json.dumps({"training": training}))
    scores = claims.validation_of(tmp_path)
    assert scores == {"lines": {"h": 0.6, "q": 0.5}}  # a learner's replicates averaged
