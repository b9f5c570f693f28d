"""Tuning never sees the test split: list-valued parameters become a candidate grid, each
candidate is trained or run on the train split only and scored on its validation part, the
best is kept and evaluated on the test split, and every score is recorded."""

import json
import sqlite3

import pytest

from harness import pipeline
from harness.spec.candidates import TUNE_KEY
from harness.errors import ConfigError
from harness.running import planning
from harness.spec.suite import load_suite
from tests.conftest import TINY_SUITE

LINES_ONLY = TINY_SUITE[:TINY_SUITE.index("  - name: desk")].replace("    train: 1\n", "    train: 4\n")


def _suite(write_suite, policies: str, name="t.yaml"):
    return load_suite(write_suite(LINES_ONLY + "policies:\n" + policies, name))


def test_list_values_become_a_grid_validated_per_candidate(write_suite):
    resolved = _suite(write_suite, "  - id: reward_agg\n    params: {iterations: 1, rollins: [4, 6], "
                                   "regressor_params: {n_estimators: [3, 5], min_samples_leaf: 2}}\n")
    grid = resolved.policies[0].params[TUNE_KEY]
    assert [(c["rollins"], c["regressor_params"]["n_estimators"]) for c in grid] == [(4, 3), (6, 3), (4, 5), (6, 5)]
    assert all(c["regressor_params"]["min_samples_leaf"] == 2 and c["iterations"] == 1 for c in grid)
    with pytest.raises(ConfigError, match=r"policies\[0\].params.rollins"):
        _suite(write_suite, "  - id: reward_agg\n    params: {rollins: [4, -1]}\n", "bad.yaml")


def test_a_tuned_learner_trains_every_candidate_on_the_train_split_only(write_suite, tmp_path):
    resolved = _suite(write_suite, "  - id: reward_agg\n    params: {iterations: 1, rollins: [3, 6], "
                                   "regressor_params: {n_estimators: [3, 4]}}\n  - id: random\n")
    outcome = pipeline.run(resolved, tmp_path / "r", workers=1)
    assert not outcome.failures
    train_keys = {w.key for w in planning.worlds(resolved, "train")}
    test_keys = {w.key for w in planning.worlds(resolved, "test")}
    [model] = (tmp_path / "r" / "tiny" / "models").glob("*.json")
    record = json.loads(model.read_text())
    history = record["history"]
    assert len(history) == 4
    for entry in history:
        assert set(entry["validation_worlds"]) <= train_keys and not set(entry["validation_worlds"]) & test_keys
    scores = [h["validation"] for h in history]
    assert record["best_iteration"] == scores.index(max(scores)) + 1
    manifest = json.loads((tmp_path / "r" / "tiny" / "manifest.json").read_text())
    assert manifest["training"]["reward_agg@lines"]["history"] == history


def test_a_tuned_heuristic_runs_as_its_chosen_candidate(write_suite, tmp_path):
    budget = "problem: {kind: hidden_con, T: 4, budget: 6.0}\n"
    tuned = load_suite(write_suite(LINES_ONLY.replace("problem: {kind: hidden_unc, T: 4}\n", budget)
                                   + "policies:\n  - id: rear_side_voxel\n    params: {lambda: [0.0, 0.5, 3.0]}\n"))
    pipeline.run(tuned, tmp_path / "tuned", workers=1)
    [model] = (tmp_path / "tuned" / "tiny" / "models").glob("*.json")
    record = json.loads(model.read_text())
    chosen = record["history"][record["best_iteration"] - 1]["candidate"]["motion_penalty"]  # lambda
    plain = load_suite(write_suite(LINES_ONLY.replace("problem: {kind: hidden_unc, T: 4}\n", budget)
                                   + f"policies:\n  - id: rear_side_voxel\n    params: {{lambda: {chosen}}}\n",
                                   "plain.yaml"))
    pipeline.run(plain, tmp_path / "plain", workers=1)
    nodes = lambda folder: sqlite3.connect(folder / "episodes.sqlite").execute(  # noqa: E731
        "SELECT world_index, nodes FROM episodes ORDER BY world_index").fetchall()
    assert nodes(tmp_path / "tuned" / "tiny") == nodes(tmp_path / "plain" / "tiny")


@pytest.mark.slow
def test_a_tuned_heuristic_scores_the_same_in_process_and_on_two_workers(tmp_path):
    """The candidates' validation episodes run on the executor: same scores, same choice."""
    from harness.spec.config import ProblemSpec
    from harness.contracts.learner import TrainSplit
    from harness.running.executors import LocalExecutor
    from harness.running.training import InstanceHandle
    from harness.running.tuning import Tuner
    from harness.sensing.instance import build_instance
    from tests.conftest import dataset_2d

    ds = dataset_2d("parallel_lines", 25, n_rays=61)
    instances = tuple(build_instance(ds, seed, tmp_path) for seed in range(8))
    handles = tuple(InstanceHandle(ds, seed, inst.key, str(tmp_path)) for seed, inst in enumerate(instances))
    candidates = [{"lambda": value} for value in (0.0, 0.5, 3.0)]
    problem = ProblemSpec(kind="hidden_con", T=4, budget=6.0)
    serial = Tuner("rear_side_voxel", candidates, random_state=5).fit(TrainSplit(instances, frozenset()), problem)
    with LocalExecutor(2) as executor:
        split = TrainSplit(instances, frozenset(), handles=handles, map=lambda fn, args: list(executor.run(fn, args)))
        pooled = Tuner("rear_side_voxel", candidates, random_state=5).fit(split, problem)
    scores = [h["validation"] for h in serial.history_]
    assert [h["validation"] for h in pooled.history_] == scores and len(set(scores)) > 1
    assert pooled.best_iteration_ == serial.best_iteration_
