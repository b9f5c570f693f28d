"""A plug-in written against the public API of the README (registry, world, scene, policy)
works in a suite, and passes the shipped world check."""

import textwrap

from tests.conftest import run_cli

PLUGIN = '''
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from harness import registry
from harness.policy import Policy
from harness.scene import Body, Scene
from harness.world import WorldGenerator


class Params(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    count: int = Field(4, ge=1, le=20)


def generate(rng, params, dimension):
    bodies = [Body("box", (6.0, 6.0, 0.05), (0.0, 0.0, -0.025), role="support")]
    for _ in range(params.count):
        x, y = rng.uniform(-2.0, 2.0, size=2)
        bodies.append(Body("cylinder", (0.15, 1.0), (float(x), float(y), 0.5), role="target"))
    scene = Scene(tuple(bodies), (-3.0, -3.0, 0.0), (3.0, 3.0, 1.5))
    return scene.to_2d() if dimension == 2 else scene


WORLD = WorldGenerator(
    generate=generate, Params=Params,
    pose_graph={3: {"kind": "dome", "n": 12, "radius": 3.0},
                2: {"kind": "uniform", "n": 20, "lo": (-2.8, -2.8, 0.5), "hi": (2.8, 2.8, 0.5), "look": "centre"}},
    voxel_size={3: 0.1, 2: 0.1})


class FirstFeasible(Policy):
    def act(self, obs, world=None):
        return int(np.flatnonzero(obs.feasible)[0])


registry.register("world", "pillars_readme", "readme_plugin:WORLD", "pillars")
registry.register("policy", "first_feasible", "readme_plugin:FirstFeasible", "first feasible node")
'''

SUITE = """
name: readme_plugin
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: pillars, world: pillars_readme, dimension: 2, test: 2}
policies:
  - id: first_feasible
  - id: random
plugins: [readme_plugin]
"""


def test_readme_style_plugin_runs_in_a_suite(tmp_path):
    (tmp_path / "readme_plugin.py").write_text(textwrap.dedent(PLUGIN))
    (tmp_path / "suite.yaml").write_text(SUITE)
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    table = (tmp_path / "r" / "readme_plugin" / "table.csv").read_text().splitlines()
    assert [line.split(",")[1] for line in table[1:]] == ["first_feasible", "random"]


def test_plugin_world_passes_the_shipped_check(tmp_path, monkeypatch):
    (tmp_path / "readme_plugin.py").write_text(textwrap.dedent(PLUGIN))
    monkeypatch.syspath_prepend(str(tmp_path))
    import readme_plugin  # noqa: F401  (registers its ids)
    from harness.checks import check_world

    figures = check_world("pillars_readme", dimension=2)
    assert figures["surface_voxels"] > 0 and figures["visible_share"] >= 0.5
