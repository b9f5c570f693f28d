"""The Open3D ray-casting backend agrees with PyBullet on every built-in world: per-ray
hits and ranges, and covered voxels per node. Tolerances: hit masks agree on >= 99.9% of
rays, range differences median < 1 mm and 99th percentile < 5 mm, covered-voxel Jaccard
>= 0.99 per node on average."""

import numpy as np
import pytest

pytest.importorskip("open3d")

from harness import registry  # noqa: E402
from harness.spec.config import DatasetSpec  # noqa: E402
from harness.spec.suite import resolve_dataset  # noqa: E402
from harness.sensing.instance import render_instance  # noqa: E402
from harness.sensing.voxels import unpack_bits  # noqa: E402
from tests.conftest import world_params  # noqa: E402

# a recorded world is read, not rendered: no backend to compare
WORLDS = [w for w in registry.ids("world") if not w.startswith("_") and registry.resolve("world", w).record is None]


@pytest.mark.parametrize("dimension", [3, 2])
@pytest.mark.parametrize("world", WORLDS)
def test_open3d_matches_pybullet(world, dimension):
    if dimension not in registry.resolve("world", world).dimensions:
        pytest.skip(f"{world} has no {dimension}D version")
    kind = "depth_camera" if dimension == 3 else "planar_laser"
    built = {}
    for backend in ("pybullet", "open3d"):
        ds = resolve_dataset(DatasetSpec(name="x", world=world, dimension=dimension, test=1, params=world_params(world),
                                         sensor={"kind": kind, "backend": backend}), None)
        built[backend] = render_instance(ds, 3)
    a, b = built["pybullet"], built["open3d"]
    assert a.scene_fingerprint == b.scene_fingerprint
    hit_a, hit_b = a.hit_kind >= 0, b.hit_kind >= 0
    assert (hit_a == hit_b).mean() >= 0.999
    assert (a.hit_kind == b.hit_kind).mean() >= 0.999
    both = hit_a & hit_b
    error = np.abs(a.ranges[both] - b.ranges[both])
    assert np.median(error) < 1e-3 and np.percentile(error, 99) < 5e-3
    ca, cb = unpack_bits(a.covered, a.n_surface), unpack_bits(b.covered, b.n_surface)
    union = (ca | cb).sum(1)
    jaccard = ((ca & cb).sum(1)[union > 0] / union[union > 0]).mean()
    assert jaccard >= 0.99


def test_open3d_is_accepted_in_a_suite(tiny_suite):
    from harness.spec.suite import load_suite

    text = tiny_suite.read_text().replace("{kind: depth_camera, width: 40, height: 30}",
                                          "{kind: depth_camera, width: 40, height: 30, backend: open3d}")
    tiny_suite.write_text(text)
    resolved = load_suite(tiny_suite)
    assert resolved.datasets[1].sensor["backend"] == "open3d"
    assert resolved.datasets[0].sensor["backend"] == "pybullet"


def test_uniform_poses_are_outside_bodies():
    ds = resolve_dataset(DatasetSpec(name="x", world="forest", test=1), None)
    for seed in range(4):
        instance = render_instance(ds, seed)
        scene = instance.scene()
        assert not scene.inside_any(instance.positions, margin=0.05).any()
