"""Mesh worlds: desk_objects, mesh_file and monastery build what they say, deterministic per
seed; a mesh_file path is taken from the suite's folder and its contents key the cache."""

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from harness.spec.config import DatasetSpec
from harness.contracts.scene import PYBULLET_DATA, Body, Scene
from harness.sensing.instance import instance_key, make_scene, render_instance
from harness.spec.suite import load_suite, resolve_dataset
from tests.conftest import bunny_path

DATA = Path(pybullet_data.getDataPath())


def dataset(world, dimension=3, **params):
    return resolve_dataset(DatasetSpec(name="x", world=world, dimension=dimension, test=1, params=params), None)


def test_primitive_scenes_keep_their_fingerprint():
    """Mesh fields are left out of a primitive's JSON: scenes (and caches) from before mesh
    bodies existed keep their fingerprint (value pinned from the previous release)."""
    scene = Scene((Body("box", (1.0, 2.0, 3.0), (0.0, 0.0, 1.5)),), (-1.0, -1.0, 0.0), (1.0, 1.0, 3.0))
    assert scene.fingerprint() == "2eb6a801a6b19257"


def test_desk_objects_are_real_meshes_on_the_desk_without_overlap():
    for seed in range(4):
        scene = make_scene(dataset("desk_objects"), seed)
        objects = scene.targets
        assert len(objects) >= 1
        for body in objects:
            assert body.shape == "mesh" and body.mesh_file.startswith(PYBULLET_DATA)
            vertices = body.mesh().vertices - body.position
            c, s = np.cos(-body.yaw), np.sin(-body.yaw)  # back into the body frame
            local = np.stack([c * vertices[:, 0] - s * vertices[:, 1], s * vertices[:, 0] + c * vertices[:, 1],
                              vertices[:, 2]], -1)
            assert abs(body.mesh().bounds[0, 2] - 0.74) < 1e-6  # standing on the desk top
            assert np.allclose(np.ptp(local, axis=0), body.size, atol=1e-6)  # scaled to its declared size
            assert 0.08 - 1e-9 <= max(body.size) <= 0.25 + 1e-9
        for i, a in enumerate(objects):
            for b in objects[i + 1:]:
                ra, rb = np.hypot(*a.size[:2]) / 2, np.hypot(*b.size[:2]) / 2
                assert np.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1]) > ra + rb
    assert make_scene(dataset("desk_objects"), 2).fingerprint() == make_scene(dataset("desk_objects"), 2).fingerprint()


def test_desk_objects_pool_picks_the_meshes():
    files = {b.mesh_file for s in range(3) for b in make_scene(dataset("desk_objects", pool="random_urdfs"), s).targets}
    assert files and all("random_urdfs/" in f for f in files)


def test_mesh_file_is_scaled_to_size_on_the_ground():
    scene = make_scene(dataset("mesh_file", path=bunny_path(), size=0.5), 0)
    (target,) = scene.targets
    lo, hi = target.mesh().bounds
    assert max(hi - lo) == pytest.approx(0.5, abs=1e-9)
    assert abs(lo[2]) < 1e-9
    assert any(b.role == "support" for b in scene.bodies)


def test_mesh_folder_draws_one_file_per_seed(tmp_path):
    for name in ("bunny.obj", "duck.obj"):
        shutil.copy(DATA / name, tmp_path / name)
    ds = dataset("mesh_file", path=str(tmp_path))
    drawn = {Path(make_scene(ds, seed).targets[0].mesh_file).name for seed in range(12)}
    assert drawn == {"bunny.obj", "duck.obj"}


def test_relative_mesh_path_is_taken_from_the_suite_folder_and_its_contents_key_the_cache(tmp_path, monkeypatch):
    (tmp_path / "data").mkdir()
    shutil.copy(DATA / "bunny.obj", tmp_path / "data" / "thing.obj")
    suite = tmp_path / "suite.yaml"
    suite.write_text(textwrap.dedent("""
        name: m
        problem: {kind: hidden_unc, T: 2}
        datasets:
          - {name: m, world: mesh_file, params: {path: data/thing.obj}, test: 1}
        policies:
          - id: random
        """))
    monkeypatch.chdir("/")
    resolved = load_suite(suite)
    assert resolved.datasets[0].params["path"] == str(tmp_path / "data" / "thing.obj")
    before = instance_key(resolved.datasets[0], 0)
    shutil.copy(DATA / "duck.obj", tmp_path / "data" / "thing.obj")  # same name, other mesh
    assert instance_key(load_suite(suite).datasets[0], 0) != before


def test_2d_mesh_worlds_slice_the_meshes():
    for world, params in (("mesh_file", {"path": bunny_path()}), ("desk_objects", {}), ("monastery", {})):
        ds = dataset(world, dimension=2, **params)
        instance = render_instance(ds, 1)
        assert instance.grid.shape[2] == 1 and instance.n_surface > 0
        scene = instance.scene()
        # the laser's hits are on the slice: every target hit lies at the plane's height
        hits = np.concatenate([instance.hit_points(v)[instance.hit_kind[v] == 1] for v in range(instance.n_nodes)])
        assert np.allclose(hits[:, 2], scene.plane_height, atol=1e-6)


def test_monastery_region_is_inside_the_building_and_varies():
    regions = set()
    for seed in range(3):
        scene = make_scene(dataset("monastery"), seed)
        lo, hi = np.asarray(scene.workspace_lo), np.asarray(scene.workspace_hi)
        assert np.allclose(hi - lo, (8.0, 8.0, 6.0))
        (building,) = scene.bodies
        b_lo, b_hi = building.mesh().bounds
        assert np.all(lo[:2] >= b_lo[:2] - 1e-6) and np.all(hi[:2] <= b_hi[:2] + 1e-6)
        regions.add(tuple(scene.meta["region"]))
    assert len(regions) == 3


def test_mesh_loader_repairs_duplicates_and_degenerate_faces(tmp_path):
    from harness.contracts.meshes import load_mesh

    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 2 2\nf 1 2 3\nf 1 2 3\nf 1 1 2\n")
    mesh = load_mesh(tmp_path / "m.obj")
    assert len(mesh.faces) == 1 and len(mesh.vertices) == 3


def test_uniform_poses_stay_out_of_closed_parts_of_open_meshes():
    """The monastery mesh is not watertight; its pillars are closed: no pose inside one."""
    instance = render_instance(dataset("monastery", dimension=2), 1)
    scene = instance.scene()
    (building,) = scene.bodies
    assert not building.mesh().is_watertight
    assert not scene.inside_any(instance.positions, margin=0.05).any()
