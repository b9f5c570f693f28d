"""Coverage that says what it measures: the reward is coverage of what the pose graph can
see; each stored episode keeps its world's visible share of the target surface, which
the datasets table, table.csv, the export and the `surface` measure carry."""

from __future__ import annotations

import csv
import math

import numpy as np

import pytest

from tests.conftest import TINY_SUITE, run_cli


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("surface")
    (folder / "suite.yaml").write_text(TINY_SUITE.replace("name: tiny", "name: tiny\nisolation: none"))
    done = run_cli("run", "suite.yaml", "--results", folder / "r", "--workers", "1", "--quiet", cwd=folder)
    assert done.returncode == 0, done.stderr
    return folder / "r" / "tiny"


def test_each_episode_keeps_its_worlds_visible_share_of_the_target_surface(tiny_run):
    from harness.results import load
    from harness.running.planning import worlds
    from harness.sensing.instance import build_instance

    results = load(tiny_run)
    episodes = results.episodes
    resolved = results.resolved
    for world in worlds(resolved, "test"):
        dataset = resolved.datasets[world.dataset_index]
        instance = build_instance(dataset, world.seed, tiny_run.parent / ".cache" / "instances")
        share = instance.visible_count / instance.n_surface
        mine = episodes[(episodes.dataset == dataset.name) & (episodes.world_index == world.index)]
        assert len(mine) == 2 and 0 < share <= 1
        assert mine.visible_share.tolist() == [share, share]
        # the surface measure: the final reward (coverage of the visible part) times that share
        assert mine.surface.tolist() == pytest.approx((mine.final_reward * share).tolist(), abs=1e-15)
    assert (episodes.visible_share < 1).any()  # some pose graph misses part of the surface: surface < final there
    assert (episodes.surface <= episodes.final_reward).all() and (episodes.surface < episodes.final_reward).any()


def test_the_tables_carry_the_visible_share_and_scores_csv_the_surface_coverage(tiny_run):
    from harness.results import load

    episodes = load(tiny_run).episodes
    expected = episodes.groupby("dataset").apply(lambda d: d.groupby("world_index").visible_share.first().mean())
    with open(tiny_run / "table.csv") as f:
        table = list(csv.DictReader(f))
    assert {r["dataset"] for r in table} == {"lines", "desk"}
    for r in table:
        assert float(r["visible_share"]) == pytest.approx(expected[r["dataset"]], abs=1e-6)
    with open(tiny_run / "scores.csv") as f:
        scores = list(csv.DictReader(f))
    by_key = {(e.dataset, e.policy, e.world_index): e.surface for e in episodes.itertuples()}
    for r in scores:
        assert float(r["surface_coverage"]) == by_key[(r["dataset"], r["policy"], int(r["world_index"]))]
    page = (tiny_run / "report.html").read_text()
    shown = f"{100 * expected['desk']:.0f}%"
    assert ">visible</th>" in page and f"<td>{shown}</td>" in page


def test_an_episode_stored_before_the_share_was_kept_has_no_surface_score():
    from harness.spec.measures import score

    row = {"final_reward": 0.8, "cumulative": [0.1, 0.8], "visible_share": -1.0}
    assert math.isnan(score(row, "surface")) and score(row, "final") == 0.8
    assert score(dict(row, visible_share=0.5), "surface") == 0.4


@pytest.mark.slow
def test_each_episode_keeps_its_reconstruction_scores_and_reports_by_them(tiny_run):
    from harness.results import load
    from harness.running.planning import worlds
    from harness.sensing.instance import build_instance
    from harness.sensing.reconstruction import reconstruction

    results = load(tiny_run)
    episodes = results.episodes
    world = worlds(results.resolved, "test")[0]
    dataset = results.resolved.datasets[world.dataset_index]
    instance = build_instance(dataset, world.seed, tiny_run.parent / ".cache" / "instances")
    store = {r.policy: r for r in episodes[(episodes.dataset == dataset.name)
                                            & (episodes.world_index == world.index)].itertuples()}
    from harness.running.store import Store

    rows = Store(tiny_run, "tiny", create=False).rows()
    assert rows
    for row in rows:
        if row["dataset"] == dataset.name and row["world_index"] == world.index and row["split"] == "test":
            assert (store[row["policy"]].chamfer, store[row["policy"]].fscore) == reconstruction(instance, row["nodes"])
    with open(tiny_run / "scores.csv") as f:
        scores = list(csv.DictReader(f))
    by_key = {(e.dataset, e.policy, e.world_index): e for e in episodes.itertuples()}
    for r in scores:
        e = by_key[(r["dataset"], r["policy"], int(r["world_index"]))]
        assert float(r["neg_chamfer"]) == -e.chamfer and float(r["fscore"]) == e.fscore
    suite = (tiny_run.parent.parent / "suite.yaml").read_text()
    for measure, said in (("chamfer", "Negated chamfer distance"), ("fscore", "F-score at one voxel")):
        (tiny_run.parent.parent / f"{measure}.yaml").write_text(suite + f"report: {{measure: {measure}}}\n")
        done = run_cli("run", f"{measure}.yaml", "--results", tiny_run.parent, "--workers", "1", "--quiet",
                       cwd=tiny_run.parent.parent)
        assert done.returncode == 0, done.stderr
        assert (tiny_run / "table.md").read_text().startswith(said), (tiny_run / "table.md").read_text()[:80]
        assert (tiny_run / "compare.csv").exists() and (tiny_run / "aggregate.csv").read_text().count("\n") > 1


def test_each_step_keeps_its_travel_and_a_budgeted_dataset_has_a_travel_figure(tiny_run):
    from harness.results import load

    results = load(tiny_run)
    last = results.steps.sort_values("t").groupby(["dataset", "policy", "world_index"]).tail(1)
    travel = results.episodes.set_index(["dataset", "policy", "world_index"]).travel
    for step in last.itertuples():
        assert step.travel == travel[(step.dataset, step.policy, step.world_index)]  # summed as the episode sums
    assert (results.steps[results.steps.t == 0].travel == 0).all()
    assert (tiny_run / "travel_desk.png").exists() and not (tiny_run / "travel_lines.png").exists()  # desk is budgeted


def test_an_episode_stored_without_its_travel_gets_it_from_its_nodes_and_the_cached_positions(tiny_run):
    """Stores from before the metres after each step were kept: the report computes them
    from each episode's nodes and its world's node positions, exactly as the episode did."""
    import json
    import sqlite3

    from harness.reporting.report import with_travel
    from harness.spec.suite import resolve_suite
    from harness.spec.config import Suite

    db = sqlite3.connect(tiny_run / "episodes.sqlite")
    db.row_factory = sqlite3.Row
    rows = [dict(r, nodes=json.loads(r["nodes"]), cumulative=json.loads(r["cumulative"]),
                 travelled=json.loads(r["travelled"])) for r in db.execute("SELECT * FROM episodes")]
    db.close()
    resolved = resolve_suite(Suite(**json.loads(json.dumps(__import__("yaml").safe_load(TINY_SUITE)))))
    cache = tiny_run.parent / ".cache" / "instances"
    desk = [r for r in rows if r["dataset"] == "desk"]
    assert desk and all(len(r["travelled"]) == len(r["cumulative"]) for r in desk)
    filled = with_travel([dict(r, travelled=[]) for r in rows], resolved, cache)
    for before, after in zip(rows, filled):
        if before["dataset"] == "desk":
            assert after["travelled"] == before["travelled"]  # the same floats, summed the same way
        else:
            assert after["travelled"] == []  # an unbudgeted dataset draws no travel figure
    assert with_travel([dict(r, travelled=[]) for r in desk], resolved, tiny_run / "nowhere")[0]["travelled"] == []


def test_an_unbounded_measure_keeps_its_interval_and_its_headroom_is_never_saturated():
    from harness.reporting.compare import comparisons
    from harness.reporting.styles import policy_styles
    from harness.reporting.tables import summary_table

    # Chamfer distances of a few centimetres: negated, every value below 0 and the headroom tiny
    rows = [{"dataset": "d", "policy": p, "split": "test", "world_index": w, "final_reward": 0.5, "cumulative": [0, 0.5],
             "chamfer": c + 0.002 * w} for p, c in (("random", 0.030), ("oracle_greedy", 0.020)) for w in range(6)]
    records = {r["policy"]: r for r in summary_table(rows, ["d"], ["random", "oracle_greedy"], measure="chamfer")}
    assert -0.04 < records["random"]["ci_lo"] < records["random"]["ci_hi"] < 0  # not clipped to [0, 1]
    styles = policy_styles([("random", "random"), ("oracle_greedy", "oracle_greedy")])
    room = next(r for r in comparisons(rows, ["d"], styles, measure="chamfer") if r["what"] == "headroom")
    assert room["mean"] == pytest.approx(0.010) and room["verdict"] == "better"  # 1 cm is a lead, not saturation


def test_the_reconstruction_scores_are_kept_after_each_step_and_curve_the_report(tiny_run):
    """Each episode keeps its Chamfer distance and F-score after every step (the last is the
    episode's), the steps table carries them, and a report scored by one of them draws its
    curves from them."""
    from harness.reporting.scores import score_matrix
    from harness.results import load
    from harness.running.store import Store

    rows = [r for r in Store(tiny_run, "tiny", create=False).rows() if r["split"] == "test"]
    assert len(rows) == 10  # 3 lines and 2 desk worlds, 2 policies
    for r in rows:
        assert len(r["chamfer_steps"]) == len(r["fscore_steps"]) == len(r["cumulative"])
        assert (r["chamfer_steps"][-1], r["fscore_steps"][-1]) == (r["chamfer"], r["fscore"])
    steps = load(tiny_run).steps
    last = steps.sort_values("t").groupby(["dataset", "policy", "world_index"]).tail(1)
    by = {(r["dataset"], r["policy"], r["world_index"]): r for r in rows}
    for s in last.itertuples():
        assert s.chamfer == by[(s.dataset, s.policy, s.world_index)]["chamfer"]
    matrix = score_matrix([dict(r, dataset=r["dataset"]) for r in rows], "chamfer")
    r = rows[0]
    curve = matrix.curves[(r["dataset"], r["policy"])][(0, r["world_index"])]
    np.testing.assert_array_equal(curve, [-c if np.isfinite(c) else np.nan for c in r["chamfer_steps"]])
    assert (matrix.curves[(r["dataset"], r["policy"])][(0, r["world_index"])] !=
            score_matrix(rows).curves[(r["dataset"], r["policy"])][(0, r["world_index"])]).any()
