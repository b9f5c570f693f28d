"""Replicates of a trained policy (`seeds: N`): N models trained independently on the
same train split, each with a seed of its own, each played on the same test worlds."""

import json
import sqlite3

import numpy as np
import pytest

from harness import pipeline
from harness.errors import ConfigError
from harness.running.planning import make_plan
from harness.spec.suite import load_suite

SUITE = """
name: replicated
seed: 5
problem: {kind: hidden_unc, T: 4}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 16, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
    sensor: {kind: planar_laser, n_rays: 61}
    train: 3
    test: 3
policies:
  - id: random
  - id: reward_agg
    params: {iterations: 1, rollins: 2%s}%s
  - id: oracle_greedy
"""


def suite(write_suite, seeds: int | None = None, params: str = ""):
    return load_suite(write_suite(SUITE % (params, f"\n    seeds: {seeds}" if seeds else "")))


def test_each_replicate_has_a_seed_and_a_model_of_its_own_and_the_first_is_the_one_model(write_suite):
    one, three = make_plan(suite(write_suite)), make_plan(suite(write_suite, 3))
    trainings = sorted(three.trainings.items())
    assert [slot for slot, _ in trainings] == [(0, 1, 0), (0, 1, 1), (0, 1, 2)]
    assert len({t.seed for _, t in trainings}) == 3 and len({t.key for _, t in trainings}) == 3
    assert {t.train_worlds for _, t in trainings} == {one.trainings[(0, 1, 0)].train_worlds}  # the same split
    # going from one replicate to three trains two more: the first model and its episodes stay
    assert three.trainings[(0, 1, 0)].key == one.trainings[(0, 1, 0)].key
    assert {u.unit_id for u in one.units} < {u.unit_id for u in three.units}
    learner = [u for u in three.units if u.policy == "reward_agg"]
    assert sorted((u.world_index, u.replicate) for u in learner) == [(w, r) for w in range(3) for r in range(3)]
    assert len({u.episode_seed for u in learner if u.world_index == 0}) == 1  # the same episode, another model


def test_a_random_state_in_the_suite_is_the_base_of_the_replicates_seeds(write_suite):
    plan = make_plan(suite(write_suite, 3, ", random_state: 70"))
    assert [t.seed for _, t in sorted(plan.trainings.items())] == [70, 71, 72]


def test_replicates_of_an_untrained_policy_are_refused_in_one_line(write_suite):
    text = (SUITE % ("", "")).replace("  - id: random\n", "  - id: random\n    seeds: 2\n")
    with pytest.raises(ConfigError, match=r"policies\[0\]\.seeds: 'random' is not trained.*\(got 2\)"):
        load_suite(write_suite(text))


def test_two_replicates_train_apart_and_every_output_names_them(write_suite, tmp_path):
    from harness.results import load

    resolved = suite(write_suite, 2)
    outcome = pipeline.run(resolved, tmp_path / "r", workers=1)
    assert not outcome.failures and outcome.stored == 3 * 4
    out = tmp_path / "r" / "replicated"
    plan = make_plan(resolved)
    models = [(out / "models" / f"{plan.trainings[(0, 1, r)].key}.joblib").read_bytes() for r in (0, 1)]
    assert models[0] != models[1]  # two forests, two seeds
    scores = (out / "scores.csv").read_text().splitlines()
    assert scores[0].startswith("dataset,policy,replicate,world_index")
    assert sorted(line.split(",")[2] for line in scores[1:] if ",reward_agg," in line) == ["0"] * 3 + ["1"] * 3
    assert "(2 seeds: " in (out / "table.md").read_text()
    table = (out / "table.csv").read_text().splitlines()
    learner = dict(zip(table[0].split(","), next(line for line in table if ",reward_agg," in line).split(",")))
    assert learner["replicates"] == "2" and learner["n"] == "3"
    manifest = json.loads((out / "manifest.json").read_text())
    assert {"reward_agg@lines", "reward_agg@lines#1"} <= set(manifest["training"])
    episodes = load(out).episodes
    assert sorted(episodes[episodes.policy == "reward_agg"].replicate.tolist()) == [0, 0, 0, 1, 1, 1]
    assert set(episodes[episodes.policy == "random"].replicate) == {0}
    # on two workers the two models train side by side, one per worker: the same models, the same scores
    pipeline.run(resolved, tmp_path / "two", workers=2)
    again = tmp_path / "two" / "replicated"
    assert (again / "scores.csv").read_bytes() == (out / "scores.csv").read_bytes()
    assert [(again / "models" / f"{plan.trainings[(0, 1, r)].key}.joblib").read_bytes() for r in (0, 1)] == models


def test_a_store_made_before_replicates_reads_its_rows_as_replicate_zero(tiny_suite, tmp_path):
    from harness.running.store import Store

    resolved = load_suite(tiny_suite)
    pipeline.run(resolved, tmp_path / "r", workers=1)
    path = tmp_path / "r" / "tiny" / "episodes.sqlite"
    db = sqlite3.connect(path)  # the store as it was: without the columns added since
    for column in ("replicate", "visible_share", "chamfer", "fscore", "travelled", "chamfer_steps", "fscore_steps"):
        db.execute(f"ALTER TABLE episodes DROP COLUMN {column}")
    db.commit()
    db.close()
    store = Store(path.parent, "tiny")
    rows = store.rows()
    assert rows and {r["replicate"] for r in rows} == {0}
    assert {r["visible_share"] for r in rows} == {-1.0} and all(r["travelled"] == [] for r in rows)
    assert all(r["chamfer_steps"] == [] and r["fscore_steps"] == [] for r in rows)
    store.close()
    again = pipeline.run(resolved, tmp_path / "r", workers=1)
    assert again.stored == 0 and again.skipped == again.planned
    assert np.isfinite(float((tmp_path / "r" / "tiny" / "table.csv").read_text().splitlines()[1].split(",")[3]))
