"""The plug-in examples of docs/plugins.md pass their contract checks and run together in
examples/suite.yaml, from any folder."""

import pytest

from tests.conftest import ROOT, run_cli

EXAMPLES = ROOT / "examples"


@pytest.mark.parametrize("plugin, plugin_id", [("pillars", "pillars"), ("frontier", "frontier")])
def test_examples_pass_the_check(plugin, plugin_id):
    done = run_cli("check", plugin_id, "--plugins", plugin, cwd=EXAMPLES)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.strip() == f"{plugin_id}: no broken rules"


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
