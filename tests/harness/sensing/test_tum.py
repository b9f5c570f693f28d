"""Recorded worlds: a world exported as a TUM sequence and read back has the poses, ranges
and surfaces it was rendered with; the reader's conventions (OpenCV -> OpenGL axes,
intrinsics, pixel subsampling, timestamp association) are each pinned by a test."""

import numpy as np
import pytest

from harness.spec.config import DatasetSpec
from harness.errors import DataError
from harness.sensing import tum
from harness.sensing.instance import make_scene, render_instance
from harness.sensing.sensors import Open3DScene
from harness.spec.suite import resolve_dataset
from tests.conftest import exported_desk


def recorded(path, **params):
    return resolve_dataset(DatasetSpec(name="r", world="tum_rgbd", test=1, params={"path": str(path), **params}), None)


def test_export_writes_a_tum_folder(recorded_desk):
    for name in ("rgb.txt", "depth.txt", "groundtruth.txt", "intrinsics.txt"):
        assert (recorded_desk / name).is_file()
    stamps, rows = tum.read_list(recorded_desk / "depth.txt", 2)
    assert len(stamps) == 40 and np.all(np.diff(stamps) > 0)
    depth = tum.read_depth(recorded_desk / rows[0][0])
    assert depth.shape == (480, 640) and depth.dtype == np.uint16
    assert 0.3 < depth[depth > 0].min() / tum.DEPTH_FACTOR < depth.max() / tum.DEPTH_FACTOR < 4.0
    assert folder_intrinsics_of(recorded_desk) == pytest.approx(tum.INTRINSICS["fr1"], abs=1e-3)


def folder_intrinsics_of(folder):
    return tum.folder_intrinsics(folder, "auto")


def test_reloaded_poses_and_ranges_are_the_rendered_ones(recorded_desk):
    """Every recorded range equals the range Open3D casts on the original scene along the
    recorded ray (depth quantised at 1/5000 m): pins the axis flip, the intrinsics and the
    pixel subsampling together."""
    original = resolve_dataset(DatasetSpec(name="o", world="office_desk", test=1), None)
    scene = make_scene(original, 3)
    instance = render_instance(recorded(recorded_desk, poses=10, downsample=8), 0)
    caster = Open3DScene(scene)
    checked = 0
    for node in range(instance.n_nodes):
        world_dirs = instance.directions @ instance.rotations[node].T
        distance, _ = caster.cast(np.broadcast_to(instance.positions[node], world_dirs.shape), world_dirs)
        hit = instance.hit_kind[node] >= 0
        assert np.isfinite(distance[hit]).all()
        assert np.abs(distance[hit] - instance.ranges[node][hit]).max() < 2e-3
        checked += int(hit.sum())
    assert checked > 1000


def test_reloaded_surface_matches_the_visible_geometry(recorded_desk):
    """The fused coverage target lies on the surfaces the exported frames saw: within one
    voxel, >= 95% of the fused voxels are voxels some original ray hit, and >= 85% of those
    voxels are fused (tolerance: TSDF zero crossings and 640x480 vs 160x120 sampling)."""
    instance = render_instance(recorded(recorded_desk, poses=40), 0)
    original = resolve_dataset(DatasetSpec(name="o", world="office_desk", test=1, voxel_size=instance.grid.voxel_size),
                               None)
    rendered = render_instance(original, 3)
    grid = instance.grid
    points = []
    for node in range(rendered.n_nodes):
        hit = rendered.hit_kind[node] >= 0
        points.append(rendered.positions[node] + (rendered.directions[hit] @ rendered.rotations[node].T)
                      * (rendered.ranges[node][hit][:, None] + 1e-4))
    linear = grid.index(np.concatenate(points))
    visible = np.unique(linear[linear >= 0])
    assert np.isin(instance.surface, _grow(visible, grid.shape)).mean() >= 0.95
    assert np.isin(visible, _grow(instance.surface, grid.shape)).mean() >= 0.85
    assert instance.target_hit_in_surface > 0.97


def _grow(linear, shape):
    ijk = np.stack(np.unravel_index(linear, shape), -1)
    out = []
    for d in np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1])).reshape(3, -1).T:
        q = ijk + d
        ok = np.all((q >= 0) & (q < shape), axis=1)
        out.append(np.ravel_multi_index(q[ok].T, shape))
    return np.unique(np.concatenate(out))


def test_seeds_draw_different_frames_of_one_recording(recorded_desk):
    ds = recorded(recorded_desk, poses=12)
    a, b = render_instance(ds, 0), render_instance(ds, 1)
    assert not np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.surface, b.surface)  # the same recording, the same coverage target
    again = render_instance(ds, 0)
    assert np.array_equal(a.positions, again.positions) and np.array_equal(a.ranges, again.ranges)


def test_farthest_point_subsampling_spreads_the_frames():
    rng = np.random.default_rng(0)
    positions = np.concatenate([np.zeros((50, 3)), np.ones((50, 3)) * [5, 0, 0], rng.normal(size=(5, 3)) + [0, 9, 0]])
    rotations = np.repeat(np.eye(3)[None], len(positions), axis=0)
    chosen = tum.subsample(np.random.default_rng(1), positions, rotations, 3, "farthest")
    groups = {0 if i < 50 else 1 if i < 100 else 2 for i in chosen}
    assert groups == {0, 1, 2}  # one frame from each cluster, not three from the big ones
    stride = tum.subsample(np.random.default_rng(1), positions, rotations, 5, "stride")
    assert len(stride) == 5 and np.all(np.diff(stride) >= 20)


def test_association_is_nearest_within_the_tolerance():
    gt = np.array([0.0, 0.01, 0.02, 1.0])
    match = tum.associate(np.array([0.004, 0.016, 0.5, 1.019, 1.03]), gt, 0.02)
    assert match.tolist() == [0, 2, -1, 3, -1]


def test_opencv_to_opengl_axes():
    """A TUM camera at the origin with identity rotation looks along +z (OpenCV); in the
    harness's frame its forward (-z column) is world +z and its up (+y) is world -y."""
    rotation_gl = np.eye(3) @ tum.FLIP
    assert np.allclose(-rotation_gl[:, 2], [0, 0, 1])
    assert np.allclose(rotation_gl[:, 1], [0, -1, 0])
    directions, norm = tum.ray_directions((500.0, 500.0, 320.0, 240.0), np.array([240.0, 0.0]), np.array([320.0, 640.0]))
    assert np.allclose(directions[0], [0, 0, -1]) and norm[0] == pytest.approx(1.0)
    assert directions[1, 0] > 0 and directions[1, 1] > 0  # top-right pixel: right and up


def test_intrinsics_by_name_and_from_the_folder_name(tmp_path):
    folder = tmp_path / "rgbd_dataset_freiburg2_xyz"
    folder.mkdir()
    assert tum.folder_intrinsics(folder, "auto") == tum.INTRINSICS["fr2"]
    assert tum.folder_intrinsics(folder, [1, 2, 3, 4]) == (1.0, 2.0, 3.0, 4.0)
    with pytest.raises(DataError, match="cannot tell the camera"):
        tum.folder_intrinsics(tmp_path, "auto")


def test_invalid_pixels_carry_no_information(tmp_path):
    """A depth of 0 is "not measured": no hit, range 0 (the belief skips the ray)."""
    folder = exported_desk(tmp_path / "seq", poses=6)
    instance = render_instance(recorded(folder, poses=6), 0)
    none = instance.hit_kind < 0
    assert none.any() and np.all(instance.ranges[none] == 0.0)


def test_a_changed_recording_is_fused_again(tmp_path):
    """The per-process cache of fused clouds is keyed by the files' contents."""
    folder = exported_desk(tmp_path / "seq", poses=8)
    before = render_instance(recorded(folder, poses=8), 0)
    _, rows = tum.read_list(folder / "depth.txt", 2)
    for name in rows:  # every depth image 10 cm further: the fused surface moves
        path = folder / name[0]
        depth = tum.read_depth(path).astype(np.int64)
        depth[depth > 0] += 500
        import open3d as o3d

        o3d.t.io.write_image(str(path), o3d.t.geometry.Image(o3d.core.Tensor(depth.astype(np.uint16)[:, :, None])))
    after = render_instance(recorded(folder, poses=8), 0)
    assert after.key != before.key and not np.array_equal(after.surface, before.surface)
