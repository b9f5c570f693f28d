"""A plug-in written against the public API of the README (registry, world, scene, policy)
works in a suite, and passes the shipped world check."""

import textwrap

import pytest

from harness import registry
from tests.conftest import ROOT, run_cli

PLUGIN = '''
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from harness import registry
from harness.contracts.policy import Policy
from harness.contracts.scene import Body, Scene
from harness.contracts.world import WorldGenerator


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


BROKEN = '''
from pydantic import BaseModel

from harness import registry
from harness.contracts.scene import Body, Scene
from harness.contracts.world import WorldGenerator


class Loose(BaseModel):
    pass


def generate(rng, params, dimension):
    # ignores its rng (not deterministic per seed) and always makes a 3D scene without targets
    import random
    x = random.random()
    return Scene((Body("box", (0.2, 0.2, 0.2), (x, 0.0, 0.1)),), (-1.0, -1.0, 0.0), (1.0, 1.0, 1.0))


WORLD = WorldGenerator(generate=generate, Params=Loose, pose_graph={3: {"kind": "dome", "n": 6, "radius": 2.0},
                       2: {"kind": "uniform", "n": 6}}, voxel_size={3: 0.1, 2: 0.1})
registry.register("world", "broken_world", "broken_world:WORLD", "breaks the contract")
'''


def test_check_world_lists_every_broken_rule(tmp_path, monkeypatch):
    from harness.checks import ContractError, check_world

    (tmp_path / "broken_world.py").write_text(textwrap.dedent(BROKEN))
    monkeypatch.syspath_prepend(str(tmp_path))
    import broken_world  # noqa: F401

    with pytest.raises(ContractError) as raised:
        check_world("broken_world")
    problems = raised.value.problems
    assert any("Params does not refuse unknown keys" in p for p in problems)
    assert any("same seed gave different scenes" in p for p in problems)
    assert any("no target surface voxels" in p for p in problems)
    with pytest.raises(ContractError, match="returned a 3D scene"):
        check_world("broken_world", dimension=2)


@pytest.mark.parametrize("field, value, expect", [
    ("pose_graph", {"kind": "dome", "n": 4}, "The 'pose_graph' field of WorldGenerator must be a dict keyed by"),
    ("voxel_size", 0.05, "The 'voxel_size' field of WorldGenerator must be a dict keyed by"),
])
def test_a_wrong_world_declaration_is_one_line(field, value, expect, tmp_path):
    text = textwrap.dedent(PLUGIN)
    start, end = text.index("WORLD = WorldGenerator("), text.index("voxel_size={3: 0.1, 2: 0.1})") + 28
    declared = {"pose_graph": {3: {"kind": "dome", "n": 12, "radius": 3.0}}, "voxel_size": {3: 0.1}}
    declared[field] = value
    text = text[:start] + f"WORLD = WorldGenerator(generate=generate, Params=Params, **{declared!r})" + text[end:]
    (tmp_path / "readme_plugin.py").write_text(text)
    (tmp_path / "suite.yaml").write_text(SUITE)
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--quiet", cwd=tmp_path)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert expect in done.stderr


@pytest.mark.parametrize("isolation", ["process", "none"])
def test_a_policy_that_returns_a_float_is_named(isolation, tmp_path):
    plugin = textwrap.dedent(PLUGIN).replace("        return int(np.flatnonzero(obs.feasible)[0])",
                                             "        return float(np.flatnonzero(obs.feasible)[0]) + 0.7")
    (tmp_path / "readme_plugin.py").write_text(plugin)
    (tmp_path / "suite.yaml").write_text(SUITE + f"isolation: {isolation}\n")
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 1
    assert "FirstFeasible returned" in done.stderr and "(float)" in done.stderr and "not a node index" in done.stderr


def test_a_dimension_the_world_does_not_declare_is_one_line(tmp_path):
    text = textwrap.dedent(PLUGIN)
    start, end = text.index("WORLD = WorldGenerator("), text.index("voxel_size={3: 0.1, 2: 0.1})") + 28
    text = text[:start] + ("WORLD = WorldGenerator(generate=generate, Params=Params, "
                           "pose_graph={3: {'kind': 'dome', 'n': 12, 'radius': 3.0}}, voxel_size={3: 0.1})") + text[end:]
    (tmp_path / "readme_plugin.py").write_text(text)
    (tmp_path / "suite.yaml").write_text(SUITE)  # a 2D dataset
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--quiet", cwd=tmp_path)
    assert done.returncode == 2 and "declares no default pose graph and voxel size for 2D" in done.stderr


BUILTIN_POLICIES = sorted(e.id for e in registry.entries("policy")
                          if e.entry_point.split(".")[0] in ("heuristics", "oracles", "learners"))
CHECK_PARAMS = {"gym_policy": {"agent": "gym_agents:most_unobserved"}}  # the one id that needs a parameter


@pytest.mark.parametrize("policy_id", BUILTIN_POLICIES)
def test_builtin_policies_pass_the_shipped_policy_check(policy_id, monkeypatch):
    """Every registered policy id (learners through check_learner)."""
    from harness.checks import check_policy

    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    check_policy(policy_id, CHECK_PARAMS.get(policy_id))


def test_the_check_command_lists_broken_rules(tmp_path):
    (tmp_path / "broken_world.py").write_text(textwrap.dedent(BROKEN))
    done = run_cli("check", "broken_world", "--plugins", "broken_world", cwd=tmp_path)
    assert done.returncode == 1
    lines = done.stdout.strip().splitlines()
    assert lines[-1].startswith("broken_world: ") and lines[-1].endswith("broken rules")
    assert any("Params does not refuse unknown keys" in line for line in lines)
    assert any("(2D)" in line and "returned a 3D scene" in line for line in lines)
    good = run_cli("check", "random")
    assert good.returncode == 0 and good.stdout.strip().splitlines()[-1] == "random: no broken rules"
    assert "ok     policy random: plays hidden_con feasibly and deterministically" in good.stdout  # each rule by name
    unknown = run_cli("check", "radnom")
    assert unknown.returncode == 2 and "did you mean 'random'" in unknown.stderr


def test_the_policy_check_finds_a_policy_that_ignores_its_rng(tmp_path, monkeypatch):
    from harness.checks import policy_problems

    (tmp_path / "moody.py").write_text(textwrap.dedent('''
        import random

        import numpy as np

        from harness import registry
        from harness.contracts.policy import Policy


        class Moody(Policy):
            def act(self, obs, world=None):
                feasible = np.flatnonzero(obs.feasible)
                return int(feasible[random.randrange(len(feasible))])


        registry.register("policy", "moody", "moody:Moody", "uses the global random module")
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    import moody  # noqa: F401

    problems = policy_problems("moody")
    assert any("the same episode seed gave different nodes" in p for p in problems)
    assert any("Params" not in p for p in problems)


def test_a_loose_params_class_is_warned_about_once(tmp_path, capsys, monkeypatch):
    import harness.spec.validation

    monkeypatch.setattr(harness.spec.validation, "_WARNED", set())  # other tests may have warned already
    (tmp_path / "broken_world.py").write_text(textwrap.dedent(BROKEN))
    suite = tmp_path / "suite.yaml"
    suite.write_text(textwrap.dedent("""
        name: loose
        problem: {kind: hidden_unc, T: 2}
        plugins: [broken_world]
        datasets:
          - {name: a, world: broken_world, test: 1}
          - {name: b, world: broken_world, test: 1, params: {anything: 1}}
        policies:
          - id: random
    """))
    from harness.spec.suite import load_suite

    load_suite(suite)
    err = capsys.readouterr().err
    assert err.count("warning: world 'broken_world': its Params does not refuse unknown keys") == 1
    assert len(err.strip().splitlines()) == 1
