"""Bad input files (meshes, recorded sequences): one line naming the file, exit code 2,
no traceback, nothing written. The suite file sits next to the data, so relative paths
are taken from the suite's folder."""

import shutil
import textwrap

import numpy as np
import pytest

from harness.cli import main

MESH_SUITE = """
name: meshes
seed: 1
problem: {kind: hidden_unc, T: 2}
datasets:
  - name: m
    world: mesh_file
    params: {path: PATH}
    pose_graph: {kind: dome, n: 6}
    test: 1
policies:
  - id: random
"""

TUM_SUITE = """
name: recorded
seed: 1
problem: {kind: hidden_unc, T: 2}
datasets:
  - name: r
    world: tum_rgbd
    params: {path: PATH, poses: 5}
    EXTRA
    test: 1
policies:
  - id: random
"""


def run(tmp_path, capsys, template, path, extra=""):
    suite = tmp_path / "suite.yaml"
    suite.write_text(textwrap.dedent(template).replace("PATH", path).replace("EXTRA", extra or "dimension: 3"))
    results = tmp_path / "results"
    code = main(["run", str(suite), "--results", str(results), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("error: ") and "Traceback" not in err
    assert not results.exists()
    return err


def test_missing_mesh_folder(tmp_path, capsys):
    err = run(tmp_path, capsys, MESH_SUITE, "no_such_meshes")
    assert "datasets[0].params.path" in err and str(tmp_path / "no_such_meshes") in err


def test_folder_without_mesh_files(tmp_path, capsys):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "notes.txt").write_text("nothing here")
    err = run(tmp_path, capsys, MESH_SUITE, "meshes")
    assert "holds no mesh file" in err and str(tmp_path / "meshes") in err


def test_folder_whose_mesh_cannot_be_read(tmp_path, capsys):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "broken.stl").write_bytes(b"\x00\x01 not an stl at all")
    err = run(tmp_path, capsys, MESH_SUITE, "meshes")
    assert str(tmp_path / "meshes" / "broken.stl") in err


def test_mesh_without_triangles(tmp_path, capsys):
    (tmp_path / "empty.obj").write_text("# no faces\nv 0 0 0\nv 1 0 0\n")
    err = run(tmp_path, capsys, MESH_SUITE, "empty.obj")
    assert str(tmp_path / "empty.obj") in err and "triangles" in err


@pytest.fixture
def sequence(recorded_desk, tmp_path):
    """A copy of the exported desk next to the suite, to damage."""
    copy = tmp_path / "seq"
    shutil.copytree(recorded_desk, copy)
    return copy


def test_missing_sequence_file(sequence, tmp_path, capsys):
    (sequence / "groundtruth.txt").unlink()
    err = run(tmp_path, capsys, TUM_SUITE, "seq")
    assert str(sequence / "groundtruth.txt") in err and "no such file" in err


def test_timestamps_that_do_not_associate(sequence, tmp_path, capsys):
    lines = (sequence / "groundtruth.txt").read_text().splitlines()
    shifted = [ln if ln.startswith("#") else f"{float(ln.split()[0]) + 100:.6f} " + " ".join(ln.split()[1:])
               for ln in lines]
    (sequence / "groundtruth.txt").write_text("\n".join(shifted) + "\n")
    err = run(tmp_path, capsys, TUM_SUITE, "seq")
    assert str(sequence / "depth.txt") in err and "associate" in err


def test_depth_png_of_the_wrong_type(sequence, tmp_path, capsys):
    import open3d as o3d

    from harness.sensing.tum import read_list

    _, rows = read_list(sequence / "depth.txt", 2)
    last = sequence / rows[-1][0]
    o3d.t.io.write_image(str(last), o3d.t.geometry.Image(o3d.core.Tensor(np.zeros((480, 640, 3), np.uint8))))
    err = run(tmp_path, capsys, TUM_SUITE, "seq")
    assert str(last) in err and "16-bit single-channel" in err


def test_a_recorded_world_has_no_2d_version(sequence, tmp_path, capsys):
    err = run(tmp_path, capsys, TUM_SUITE, "seq", extra="dimension: 2")
    assert "datasets[0].dimension" in err


def test_a_recorded_world_takes_no_pose_graph(sequence, tmp_path, capsys):
    err = run(tmp_path, capsys, TUM_SUITE, "seq", extra="pose_graph: {kind: dome, n: 5}")
    assert "datasets[0].pose_graph" in err


def test_export_refuses_an_existing_folder(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    code = main(["export-tum", "office_desk", "--poses", "3", "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "already exists" in err and len(err.splitlines()) == 1
