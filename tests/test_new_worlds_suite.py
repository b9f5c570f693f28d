"""Every new world (mesh and recorded) runs in one suite with every built-in policy:
heuristics, floors, the four learners, the Gymnasium agent adapter and both oracles;
the recorded desk is evaluated with the models of the mesh desk (train_from)."""

import sqlite3

import pytest

from harness import registry
from harness.cli import main
from tests.conftest import ROOT, bunny_path

SUITE = """
name: new_worlds
seed: 5
problem: {{kind: hidden_con, T: 3, budget: 8.0}}
sensor: {{kind: depth_camera, width: 40, height: 30}}
plugins: [gym_agents]
datasets:
  - name: desk_objects
    world: desk_objects
    pose_graph: {{kind: dome, n: 10, radius: 1.3, elevation: [20, 65]}}
    train: 2
    test: 1
  - name: bunny
    world: mesh_file
    params: {{path: {bunny}}}
    pose_graph: {{kind: dome, n: 10}}
    train: 2
    test: 1
  - name: monastery_2d
    world: monastery
    dimension: 2
    sensor: {{kind: planar_laser, n_rays: 91, max_range: 6.0}}
    pose_graph: {{kind: uniform, n: 12, look: random}}
    problem: {{kind: hidden_con, T: 3, budget: 30.0}}   # 12 poses over 8 x 8 m
    train: 2
    test: 1
  - name: monastery
    world: monastery
    pose_graph: {{kind: uniform, n: 10, look: random}}
    problem: {{kind: hidden_con, T: 3, budget: 30.0}}
    train: 2
    test: 1
  - name: recorded
    world: tum_rgbd
    params: {{path: {recorded}, poses: 10, downsample: 16}}
    voxel_size: 0.025
    train_from: desk_objects
    test: 1
policies:
{policies}
"""
SMALL = {"reward_agg": "{iterations: 1, rollins: 3}", "reward_ft": "{rollins: 2}",
         "qval_agg": "{iterations: 1, rollins: 3, q_actions: 2}", "qval_ft": "{rollins: 2, q_actions: 2}",
         "gym_policy": '{agent: "gym_agents:most_unobserved"}'}


@pytest.mark.slow
def test_every_policy_on_every_new_world(tmp_path, recorded_desk, monkeypatch):
    import shutil

    shutil.copy(ROOT / "examples" / "gym_agents.py", tmp_path / "gym_agents.py")
    # the built-in policies (other tests register plug-ins in this process)
    ids = sorted({id for kind, id, *_ in registry._BUILTINS if kind in ("policy", "metric")})
    policies = "\n".join(f"  - id: {p}" + (f"\n    params: {SMALL[p]}" if p in SMALL else "") for p in ids)
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE.format(bunny=bunny_path(), recorded=recorded_desk, policies=policies))
    results = tmp_path / "results"
    assert main(["run", str(suite), "--results", str(results), "--quiet"]) == 0
    with sqlite3.connect(results / "new_worlds" / "episodes.sqlite") as db:
        pairs = set(db.execute("SELECT dataset, policy FROM episodes").fetchall())
    datasets = ("desk_objects", "bunny", "monastery_2d", "monastery", "recorded")
    assert pairs == {(d, p) for d in datasets for p in ids}
