"""`train_from`: a dataset evaluated with the models trained on another dataset's train
split ("train on synthetic desks, test on a recorded desk"): validated, one model per
learner, and end to end on an exported sequence."""

import sqlite3

import pytest

from harness.errors import ConfigError, UnknownId
from harness.running.planning import plan, trainings
from harness.spec.suite import load_suite

SUITE = """
name: synthetic_to_recorded
seed: 3
problem: {{kind: hidden_unc, T: 3}}
datasets:
  - name: synthetic
    world: office_desk
    pose_graph: {{kind: dome, n: 12, radius: 1.3, elevation: [20, 65]}}
    sensor: {{kind: depth_camera, width: 40, height: 30}}
    train: {train}
    test: 2
  - name: recorded
    world: tum_rgbd
    params: {{path: {path}, poses: 12, downsample: 16}}
    voxel_size: 0.025
    train_from: {source}
    train: {recorded_train}
    test: 2
policies:
  - id: random
  - id: reward_agg
    params: {{iterations: 1, rollins: 3}}
  - id: average_entropy
    params: {{lambda: [0.0, 0.5]}}
  - id: oracle_greedy
"""


def suite(write_suite, path, source="synthetic", train=2, recorded_train=0):
    return write_suite(SUITE.format(path=path, source=source, train=train, recorded_train=recorded_train))


def test_recorded_dataset_uses_the_synthetic_model(write_suite, recorded_desk):
    resolved = load_suite(suite(write_suite, recorded_desk))
    models = trainings(resolved)
    for p_index in (1, 2):  # the learner and the tuned heuristic
        synthetic, recorded = models[(0, p_index, 0)], models[(1, p_index, 0)]
        assert recorded.key == synthetic.key and recorded.dataset_index == 0
        assert recorded.train_worlds == synthetic.train_worlds and len(recorded.train_worlds) == 2
    units = [u for u in plan(resolved) if u.dataset == "recorded"]
    assert len(units) == 2 * 4
    # train_from leaves the other datasets' hashes alone; the recorded dataset's dump names it
    assert "train_from" not in resolved.to_json()["datasets"][0]
    assert resolved.to_json()["datasets"][1]["train_from"] == "synthetic"


@pytest.mark.parametrize("source, train, recorded_train, error, text", [
    ("nowhere", 2, 0, UnknownId, "datasets[1].train_from"),
    ("recorded", 2, 0, ConfigError, "cannot train from itself"),
    ("synthetic", 2, 3, ConfigError, "datasets[1].train"),
    ("synthetic", 0, 0, ConfigError, "datasets[0].train"),
])
def test_train_from_is_validated(write_suite, recorded_desk, source, train, recorded_train, error, text):
    with pytest.raises(error, match=text.replace("[", r"\[").replace("]", r"\]")):
        load_suite(suite(write_suite, recorded_desk, source, train, recorded_train))


@pytest.mark.slow
def test_synthetic_to_recorded_suite_runs_end_to_end(write_suite, recorded_desk, tmp_path):
    from harness.cli import main

    path = suite(write_suite, recorded_desk)
    results = tmp_path / "results"
    assert main(["run", str(path), "--results", str(results), "--workers", "2", "--quiet"]) == 0
    folder = results / "synthetic_to_recorded"
    with sqlite3.connect(folder / "episodes.sqlite") as db:
        rows = db.execute("SELECT dataset, policy, COUNT(*) FROM episodes GROUP BY dataset, policy").fetchall()
    assert {(d, p) for d, p, _ in rows} == {(d, p) for d in ("synthetic", "recorded")
                                            for p in ("random", "reward_agg", "average_entropy", "oracle_greedy")}
    assert all(n == 2 for *_, n in rows)
    assert len(list((folder / "models").glob("*.joblib"))) == 2  # one per trained policy, not per dataset
    assert (folder / "table.md").exists() and "recorded" in (folder / "table.md").read_text()


def test_the_model_is_trained_on_the_named_dataset(write_suite, recorded_desk, tmp_path):
    """Trained under the source dataset's name and problem (the recorded dataset's own
    problem differs: T = 2), also when the learner runs on the recorded dataset only."""
    from harness.pipeline import run

    text = SUITE.format(path=recorded_desk, source="synthetic", train=2, recorded_train=0)
    text = text.replace("    voxel_size: 0.025\n", "    voxel_size: 0.025\n    problem: {kind: hidden_unc, T: 2}\n")
    text = text.replace("  - id: average_entropy\n    params: {lambda: [0.0, 0.5]}\n", "")
    text = text.replace("    params: {iterations: 1, rollins: 3}\n", "    params: {iterations: 1, rollins: 3}\n    datasets: [recorded]\n")
    resolved = load_suite(write_suite(text))
    assert resolved.datasets[1].problem.T == 2 and resolved.policies[1].datasets == ["recorded"]
    outcome = run(resolved, tmp_path / "results", workers=1)
    assert set(outcome.training_seconds) == {"reward_agg@synthetic"}
