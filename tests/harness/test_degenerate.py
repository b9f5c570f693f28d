"""Degenerate worlds and inputs are refused, never scored as zeros: a world whose workspace
or bodies are not finite, whose only target has no size, or on which no node sees a
target fails its units naming the world (exit 1, the other worlds' episodes stored); a
mesh with non-finite vertices, a recorded sequence whose timestamps repeat and intrinsics
that are not finite are one-line errors (exit 2) that leave nothing behind."""

import shutil
import textwrap

import pytest

from harness.cli import main

WORLDS = '''
from harness import registry
from harness.contracts.params import Params
from harness.contracts.scene import Body, Scene
from harness.contracts.world import WorldGenerator


def _scene(lo=(-2.0, -2.0, 0.0), hi=(2.0, 2.0, 1.5), size=(0.4, 0.4, 0.4), position=(0.0, 0.0, 0.2), role="target"):
    return Scene((Body("box", size, position, role=role),), lo, hi)


CASES = {
    "nan_workspace": lambda: _scene(lo=(float("nan"), -2.0, 0.0)),
    "empty_workspace": lambda: _scene(hi=(-3.0, 2.0, 1.5)),
    "nan_position": lambda: _scene(position=(0.0, float("nan"), 0.2)),
    "zero_target": lambda: _scene(size=(0.0, 0.4, 0.4)),
    "no_target": lambda: _scene(role="clutter"),
    "unseen_target": lambda: _scene(position=(1.9, 1.9, 0.2), size=(0.01, 0.01, 0.01)),
    "many_bodies": lambda: Scene(tuple(Body("box", (0.01, 0.01, 0.01), (0.0, 0.0, 0.1 + 1e-5 * i), role="target")
                                       for i in range(20_001)), (-2.0, -2.0, 0.0), (2.0, 2.0, 1.5)),
}

for name, make in CASES.items():
    def generate(rng, params, dimension, make=make):
        scene = make()
        return scene.to_2d() if dimension == 2 else scene

    registry.register("world", name, f"degenerate_worlds:{name.upper()}", name)
    globals()[name.upper()] = WorldGenerator(generate=generate, Params=Params,
                                             pose_graph={3: {"kind": "dome", "n": 6, "radius": 2.5},
                                                         2: {"kind": "uniform", "n": 6}},
                                             voxel_size={3: 0.1, 2: 0.1})
'''

SUITE = """
name: degenerate
seed: 2
problem: {kind: hidden_unc, T: 2}
plugins: [degenerate_worlds]
datasets:
  - {name: good, world: parallel_lines, dimension: 2, test: 2,
     pose_graph: {kind: uniform, n: 10, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}}
  - {name: bad, world: WORLD, test: 2}
policies:
  - id: random
"""


@pytest.mark.parametrize("world, expect", [
    ("nan_workspace", "workspace"), ("empty_workspace", "is empty"), ("nan_position", "not finite"),
    ("zero_target", "size that is not positive"), ("no_target", "has no target body"),
    ("unseen_target", "no node sees any target surface voxel"), ("many_bodies", "20,001 bodies (at most 20,000)")])
def test_a_degenerate_world_fails_its_units_by_name(world, expect, tmp_path, capsys):
    (tmp_path / "degenerate_worlds.py").write_text(textwrap.dedent(WORLDS))
    (tmp_path / "suite.yaml").write_text(SUITE.replace("WORLD", world))
    code = main(["run", str(tmp_path / "suite.yaml"), "--results", str(tmp_path / "r"), "--workers", "1",
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 1, err
    failed = [line for line in err.splitlines() if line.startswith("  ")]
    assert len(failed) == 2 and all("world bad/test/" in line and expect in line for line in failed), err
    assert (tmp_path / "r" / "degenerate" / "table.csv").read_text().count("good,random") == 1


def _one_line_error(capsys, code):
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("error: "), err
    return err


def test_a_mesh_with_non_finite_vertices_is_refused(tmp_path, capsys):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 1\nv 0 inf 1\n"
                                      "f 1 2 3\nf 1 2 4\nf 1 3 5\nf 2 4 5\n")
    suite = tmp_path / "suite.yaml"
    suite.write_text(textwrap.dedent("""
        name: meshes
        problem: {kind: hidden_unc, T: 2}
        datasets:
          - {name: m, world: mesh_file, params: {path: bad.obj}, pose_graph: {kind: dome, n: 6}, test: 1}
        policies:
          - id: random
        """))
    err = _one_line_error(capsys, main(["run", str(suite), "--results", str(tmp_path / "r"), "--quiet"]))
    assert "bad.obj" in err and "2 of its 5 vertices are not finite" in err
    assert not (tmp_path / "r").exists()


@pytest.fixture
def sequence(recorded_desk, tmp_path):
    copy = tmp_path / "seq"
    shutil.copytree(recorded_desk, copy)
    return copy


def _tum_suite(tmp_path, extra=""):
    suite = tmp_path / "suite.yaml"
    suite.write_text(textwrap.dedent(f"""
        name: recorded
        problem: {{kind: hidden_unc, T: 2}}
        datasets:
          - {{name: r, world: tum_rgbd, params: {{path: seq, poses: 5{extra}}}, test: 1}}
        policies:
          - id: random
        """))
    return suite


@pytest.mark.parametrize("listing", ["depth.txt", "groundtruth.txt"])
def test_a_sequence_whose_timestamps_repeat_is_refused(listing, sequence, tmp_path, capsys):
    lines = (sequence / listing).read_text().splitlines()
    data = [i for i, ln in enumerate(lines) if ln and not ln.startswith("#")]
    first = lines[data[0]].split()[0]
    for i in data:
        lines[i] = " ".join([first, *lines[i].split()[1:]])
    (sequence / listing).write_text("\n".join(lines) + "\n")
    err = _one_line_error(capsys, main(["run", str(_tum_suite(tmp_path)), "--results", str(tmp_path / "r"),
                                        "--quiet"]))
    assert str(sequence / listing) in err and "timestamps must increase" in err
    assert not (tmp_path / "r").exists()


def test_intrinsics_that_are_not_finite_are_refused(sequence, tmp_path, capsys):
    (sequence / "intrinsics.txt").write_text("525 nan 319.5 239.5\n")
    err = _one_line_error(capsys, main(["run", str(_tum_suite(tmp_path)), "--results", str(tmp_path / "r"),
                                        "--quiet"]))
    assert "intrinsics.txt" in err and "finite" in err
    err = _one_line_error(capsys, main(["export-tum", "office_desk", "--poses", "3", "--intrinsics", "1,nan,3,4",
                                        "-o", str(tmp_path / "out")]))
    assert "--intrinsics" in err and "1,nan,3,4" in err
    assert not (tmp_path / "out").exists()


REFUSING = """
from harness import registry
from harness.errors import DataError
from harness.contracts.params import Params
from harness.contracts.world import WorldGenerator


def generate(rng, params, dimension):
    raise DataError("/data/scan.ply: its header says 20000 x 20000 points (at most 10,000,000)")


REFUSING = WorldGenerator(generate=generate, Params=Params, pose_graph={3: {"kind": "dome", "n": 6, "radius": 2.5}},
                          voxel_size={3: 0.1})
registry.register("world", "refusing", "refusing_world:REFUSING", "refuses its input while rendering")
"""


def test_a_refusal_during_the_run_leaves_no_empty_store(tmp_path, capsys):
    (tmp_path / "refusing_world.py").write_text(REFUSING)
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE.replace("plugins: [degenerate_worlds]", "plugins: [refusing_world]")
                     .replace("WORLD", "refusing"))
    err = _one_line_error(capsys, main(["run", str(suite), "--results", str(tmp_path / "r"), "--workers", "1",
                                        "--quiet"]))
    assert "20000 x 20000" in err
    assert not (tmp_path / "r" / "degenerate").exists()
