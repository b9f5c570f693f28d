"""The plug-in examples of docs/plugins.md pass their contract checks and run together in
examples/suite.yaml, from any folder."""

import pytest

from tests.conftest import ROOT, run_cli

EXAMPLES = ROOT / "examples"


@pytest.mark.parametrize("plugin, plugin_id", [("pillars", "pillars"), ("frontier", "frontier")])
def test_examples_pass_the_check(plugin, plugin_id):
    done = run_cli("check", plugin_id, "--plugins", plugin, cwd=EXAMPLES)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.strip().splitlines()[-1] == f"{plugin_id}: no broken rules"


@pytest.mark.slow
def test_the_example_suite_runs_end_to_end(tmp_path):
    done = run_cli("run", EXAMPLES / "suite.yaml", "--results", tmp_path, "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    table = (tmp_path / "examples" / "table.csv").read_text()
    for name in ("frontier", "knn_agg", "proximity_count", "reward_agg_proximity", "gym_most_unobserved",
                 "pillars_2d", "pillars_3d"):
        assert name in table
    # the gym agent picks what the unobserved_voxel heuristic picks (no motion penalty)
    from harness.running.store import Store

    rows = Store(tmp_path / "examples", "examples", create=False).rows()
    final = {(r["dataset"], r["world_index"], r["policy"]): r["final_reward"] for r in rows}
    agent = {k[:2]: v for k, v in final.items() if k[2] == "gym_most_unobserved"}
    heuristic = {k[:2]: v for k, v in final.items() if k[2] == "unobserved_voxel"}
    assert agent and agent == heuristic
    # the report is made again from the store alone, the plug-ins found where the suite found them
    (tmp_path / "examples" / "table.md").unlink()
    again = run_cli("report", tmp_path / "examples", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert "proximity_count" in (tmp_path / "examples" / "table.md").read_text()


SENSOR_SUITE = """
name: tof
seed: 2
problem: {kind: hidden_unc, T: 4}
datasets:
  - name: desk_tof
    world: office_desk
    pose_graph: {kind: dome, n: 12, radius: 1.3}
    sensor: {kind: multizone_tof, zones: 8, max_range: 4.0}
    test: 2
policies:
  - id: random
  - id: rear_side_voxel
  - id: oracle_greedy
plugins: [tof_sensor]
"""


def test_the_sensor_example_measures_a_world_and_a_suite_runs_on_it(tmp_path):
    import json


    import numpy as np

    (tmp_path / "suite.yaml").write_text(SENSOR_SUITE)
    (tmp_path / "tof_sensor.py").write_text((EXAMPLES / "tof_sensor.py").read_text())
    done = run_cli("run", tmp_path / "suite.yaml", "--results", tmp_path / "r", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    from harness.reporting.scores import read_scores

    scores = read_scores(tmp_path / "r" / "tof" / "scores.csv")
    oracle, floor = scores.values("desk_tof", "oracle_greedy"), scores.values("desk_tof", "random")
    assert len(oracle) == 2 and all(0 < floor[w] <= oracle[w] <= 1 for w in oracle)
    for instance in sorted((tmp_path / "r" / ".cache" / "instances").iterdir()):
        ranges = np.load(instance / "ranges.npy").reshape(12, -1)  # 12 nodes, 64 zones each
        assert ranges.shape == (12, 64) and json.loads((instance / "meta.json").read_text())
        assert 0 < (ranges < 4.0).mean() < 1  # the desk is hit, and some zones see past it
