"""Statistics across datasets: hand-computed IQM, optimality gap, probability of
improvement and Holm adjustments; a bootstrap that resamples worlds within datasets only,
with the same draw for every policy; profiles that fall with tau and end at 0;
normalised scores of 0 for random and 1 for the oracle; and the `aggregate` and `export`
commands on real stores."""

import csv

import numpy as np
import pytest

from harness.reporting import aggregate as agg


def test_point_statistics_against_hand_computed_values():
    values = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 2.0, np.nan])
    # 10 finite values: 2 cut at each end (int(0.25 * 10)), the middle 6 averaged
    assert agg.iqm(values) == pytest.approx(np.mean([0.2, 0.3, 0.4, 0.5, 0.6, 0.7]))
    assert agg.optimality_gap(np.array([0.5, 1.2, 0.0, np.nan])) == pytest.approx((0.5 + 0.0 + 1.0) / 3)
    assert agg.mean(np.array([1.0, np.nan, 3.0])) == 2.0
    a = [np.array([1.0, 2.0, 3.0, 4.0]), np.array([5.0, 5.0])]
    b = [np.array([0.0, 2.0, 4.0, 1.0]), np.array([4.0, 6.0])]
    # dataset 1: wins on worlds 0 and 3, a tie on world 1 -> 2.5 / 4; dataset 2: 1 / 2; equal weight
    assert agg.improvement(a, b) == pytest.approx((2.5 / 4 + 0.5) / 2)
    assert agg.improvement(b, a) == pytest.approx(1 - agg.improvement(a, b))


def test_the_vectorised_bootstrap_statistics_equal_the_point_functions():
    rng = np.random.default_rng(3)
    rows = rng.normal(0.5, 0.4, size=(40, 23))
    rows[rng.random(rows.shape) < 0.1] = np.nan
    for name, fn in (("mean", agg.mean), ("iqm", agg.iqm), ("optimality_gap", agg.optimality_gap)):
        assert np.allclose(agg._rows_stat(rows, name), [fn(r) for r in rows])


def test_holm_against_a_worked_example():
    # sorted: 0.005 x 4 = 0.02; 0.01 x 3 = 0.03; 0.03 x 2 = 0.06; 0.04 x 1 = 0.04 -> 0.06 (monotone)
    adjusted = agg.holm([0.01, 0.04, 0.03, 0.005, np.nan])
    assert np.allclose(adjusted[:4], [0.03, 0.06, 0.06, 0.02]) and np.isnan(adjusted[4])
    assert np.allclose(agg.holm([0.01, 0.9]), [0.02, 0.9]) and np.allclose(agg.holm([0.6, 0.7]), 1.0)  # capped at 1


def test_the_bootstrap_resamples_within_datasets_and_keeps_their_weights():
    small = np.full((1, 2), 10.0)   # a dataset of 2 worlds
    large = np.zeros((1, 50))       # one of 50
    (record,) = agg.aggregates([small, large], ["p"], n_boot=500, seed=1)
    point, lo, hi = record["mean"]
    # every draw holds 2 worlds of the first and 50 of the second: the mean never moves
    assert point == lo == hi == pytest.approx(20 / 52)


def test_every_policy_gets_the_same_draw():
    rng = np.random.default_rng(0)
    base = rng.normal(size=(1, 30))
    tied = np.vstack([base, base])  # two policies equal on every world, different across worlds
    (forward, backward) = agg.improvements([tied], ["a", "b"], n_boot=400, seed=2)
    assert forward["probability"] == forward["ci_lo"] == forward["ci_hi"] == 0.5
    shifted = np.vstack([base, base + 0.01])
    (record,) = [r for r in agg.improvements([shifted], ["a", "b"], n_boot=400, seed=2) if r["a"] == "b"]
    assert record["probability"] == record["ci_lo"] == 1.0


def test_profiles_fall_with_tau_and_end_at_zero():
    rng = np.random.default_rng(5)
    scores = [rng.uniform(-0.2, 1.0, size=(2, n)) for n in (4, 17)]
    taus = np.linspace(0.0, 1.0, 21)
    curves = agg.profiles(scores, ["a", "b"], taus, n_boot=200, seed=3)
    for curve, lo, hi in curves.values():
        assert np.all(np.diff(curve) <= 1e-12) and curve[-1] == 0.0
        assert np.all(lo <= curve + 1e-12) and np.all(curve <= hi + 1e-12)


def test_normalised_scores_are_0_for_random_1_for_the_oracle_and_undefined_without_headroom():
    random, oracle = np.array([0.2, 0.5, 0.7]), np.array([0.8, 0.5, 0.9])
    policy = np.array([0.5, 0.6, 0.9])
    assert np.allclose(agg.normalized(random, random, oracle)[[0, 2]], 0.0)
    assert np.allclose(agg.normalized(oracle, random, oracle)[[0, 2]], 1.0)
    out = agg.normalized(policy, random, oracle)
    assert out[0] == pytest.approx(0.5) and np.isnan(out[1]) and out[2] == pytest.approx(1.0)


@pytest.fixture(scope="module")
def two_stores(tmp_path_factory):
    from harness.cli import main
    from tests.conftest import TINY_SUITE

    folder = tmp_path_factory.mktemp("stores")
    first = TINY_SUITE.replace("  - id: oracle_greedy\n", "  - id: oracle_greedy\n  - id: rear_side_voxel\n")
    second = first.replace("name: tiny", "name: other").replace("seed: 3", "seed: 4").replace(
        "  - id: rear_side_voxel\n", "  - id: rear_side_voxel\n    datasets: [lines]\n").replace(
        "  - id: oracle_greedy\n", "  - id: oracle_greedy\n    name: clairvoyant\n")  # found by its role
    for name, text in (("tiny", first), ("other", second)):
        (folder / f"{name}.yaml").write_text(text)
        assert main(["run", str(folder / f"{name}.yaml"), "--results", str(folder / "r"), "--workers", "2",
                     "--quiet"]) == 0
    return folder / "r"


def test_a_report_carries_the_aggregate_section(two_stores):
    folder = two_stores / "tiny"
    rows = list(csv.DictReader(open(folder / "aggregate.csv")))
    iqm = {r["policy"]: float(r["value"]) for r in rows if r["kind"] == "iqm"}
    assert iqm["random"] == 0.0 and set(iqm) == {"random", "rear_side_voxel"}  # oracles are the scale, not rows
    assert "Across datasets" in (folder / "report.html").read_text()
    assert all((folder / f"aggregate_{n}.png").stat().st_size > 1000 for n in ("profiles", "iqm", "improvement"))
    assert "Holm" in (folder / "compare.md").read_text()


def test_aggregate_over_two_stores_names_a_policy_absent_from_a_dataset(two_stores, tmp_path, capsys):
    from harness.cli import main

    assert main(["aggregate", str(two_stores / "tiny"), str(two_stores / "other"), "-o", str(tmp_path)]) == 0
    assert "4 datasets" in capsys.readouterr().out
    text = (tmp_path / "aggregate.md").read_text()
    assert "other/desk: rear_side_voxel did not run there" in text
    rows = list(csv.DictReader(open(tmp_path / "aggregate.csv")))
    assert {r["kind"] for r in rows} == {"mean", "iqm", "optimality_gap", "probability_of_improvement"}


def test_aggregate_over_committed_reports_equals_the_one_over_their_stores(two_stores, tmp_path, capsys):
    """A report folder without its store (scores.csv and manifest.json, as committed)
    aggregates as its store does, to the byte; one without either is refused in one line."""
    import shutil

    from harness.cli import main

    reports = []
    for name in ("tiny", "other"):
        kept = tmp_path / "reports" / name
        kept.mkdir(parents=True)
        for file in ("scores.csv", "manifest.json"):
            shutil.copy(two_stores / name / file, kept / file)
        reports.append(str(kept))
    assert main(["aggregate", str(two_stores / "tiny"), str(two_stores / "other"), "-o", str(tmp_path / "a")]) == 0
    assert main(["aggregate", *reports, "-o", str(tmp_path / "b")]) == 0
    for file in ("aggregate.csv", "aggregate.md", "aggregate.tex"):
        assert (tmp_path / "a" / file).read_bytes() == (tmp_path / "b" / file).read_bytes(), file
    (tmp_path / "reports" / "tiny" / "manifest.json").write_text("{}")
    capsys.readouterr()
    assert main(["aggregate", reports[0], "-o", str(tmp_path / "c")]) == 2
    assert not (tmp_path / "c").exists()
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "neither a results store nor a readable report" in err


def test_results_load_and_export_are_tidy(two_stores, tmp_path):
    import pandas as pd

    from harness.cli import main
    from harness.results import load

    results = load(two_stores / "tiny")
    episodes, steps = results.episodes, results.steps
    assert len(episodes) == 3 * 3 + 2 * 3  # lines: 3 test worlds, desk: 2; three policies
    assert set(episodes.policy) == {"random", "oracle_greedy", "rear_side_voxel"}
    assert (episodes.auc <= episodes.final_reward + 1e-12).all()  # the curve never falls
    final = steps.sort_values("t").groupby(["dataset", "policy", "world_index"]).cumulative.last()
    by_episode = episodes.set_index(["dataset", "policy", "world_index"]).final_reward
    assert np.allclose(final.sort_index(), by_episode.sort_index())
    assert main(["export", str(two_stores / "tiny"), "-o", str(tmp_path / "x.parquet")]) == 0
    assert pd.read_parquet(tmp_path / "x.parquet").equals(episodes)
    assert len(pd.read_parquet(tmp_path / "x.steps.parquet")) == len(steps)


def test_the_auc_measure_scores_tables_comparisons_and_aggregates(two_stores, tmp_path, capsys):
    from harness.cli import main
    from harness.results import load

    suite = (two_stores.parent / "tiny.yaml").read_text() + "report: {measure: auc}\n"
    (tmp_path / "auc.yaml").write_text(suite)
    assert main(["run", str(tmp_path / "auc.yaml"), "--results", str(tmp_path / "r"), "--workers", "1",
                 "--quiet"]) == 0
    table = list(csv.DictReader(open(tmp_path / "r" / "tiny" / "table.csv")))
    episodes = load(tmp_path / "r" / "tiny").episodes
    for row in table:
        mine = episodes[(episodes.dataset == row["dataset"]) & (episodes.policy == row["policy"])]
        assert float(row["mean"]) == pytest.approx(mine.auc.mean(), abs=1e-6)
        assert float(row["auc_mean"]) == pytest.approx(mine.auc.mean(), abs=1e-6)
        assert float(row["final_mean"]) == pytest.approx(mine.final_reward.mean(), abs=1e-6)
    assert any(float(r["mean"]) < float(r["final_mean"]) - 1e-6 for r in table)  # a different measure, really
    assert "coverage AUC" in (tmp_path / "r" / "tiny" / "compare.md").read_text()
    assert "coverage AUC" in (tmp_path / "r" / "tiny" / "aggregate.md").read_text()


@pytest.mark.slow
def test_two_runs_of_one_suite_are_two_strata_and_policies_never_paired_are_named(tmp_path):
    from tests.conftest import run_cli

    base = """
name: twice
seed: {seed}
problem: {{kind: hidden_unc, T: 3}}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {{kind: uniform, n: 12, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}}
    sensor: {{kind: planar_laser, n_rays: 31}}
    test: 3
policies: [{{id: random}}, {{id: oracle_greedy}}, {{id: {own}}}]
report: {{snapshots: [], compare: []}}
"""
    for seed, own in ((3, "average_entropy"), (4, "rear_side_voxel")):
        (tmp_path / f"s{seed}.yaml").write_text(base.format(seed=seed, own=own))
        done = run_cli("run", tmp_path / f"s{seed}.yaml", "--results", tmp_path / f"r{seed}", "--quiet", cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-2000:]
    done = run_cli("aggregate", tmp_path / "r3" / "twice", tmp_path / "r4" / "twice", "-o", tmp_path / "agg",
                   cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    text = (tmp_path / "agg" / "aggregate.md").read_text()
    assert "over 2 dataset(s)" in text
    assert "average_entropy and rear_side_voxel never ran on a common dataset" in text
