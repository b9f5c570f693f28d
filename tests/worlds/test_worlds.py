"""Every registered world passes `check_world`, in 3D and 2D, also across processes."""

import json
import subprocess
import sys

import numpy as np
import pytest

from harness import registry
from harness.checks import COVERAGE_FLOOR, check_world
from tests.conftest import ROOT, world_params

WORLDS = [w for w in registry.ids("world") if not w.startswith("_")]


@pytest.mark.slow
@pytest.mark.parametrize("dimension", [3, 2])
@pytest.mark.parametrize("world", WORLDS)
def test_check_world(world, dimension, request):
    if dimension not in registry.resolve("world", world).dimensions:
        pytest.skip(f"{world} has no {dimension}D version")
    recorded = request.getfixturevalue("recorded_desk") if world == "tum_rgbd" else None
    report = check_world(world, seed=5, dimension=dimension, params=world_params(world, recorded))
    assert report["surface_voxels"] > 0
    assert report["visible_share"] >= COVERAGE_FLOOR
    assert report["target_hit_in_surface"] > 0.98


_CHILD = """
import hashlib, json, sys
from harness.spec.config import DatasetSpec
from harness.spec.suite import resolve_dataset
from harness.sensing.instance import render_instance
ds = resolve_dataset(DatasetSpec(name="x", world=sys.argv[1], test=1, dimension=int(sys.argv[2]),
                                 params=json.loads(sys.argv[3])), None)
inst = render_instance(ds, 11)
print(json.dumps({"scene": inst.scene_fingerprint, "covered": hashlib.sha256(inst.covered.tobytes()).hexdigest(),
                  "ranges": hashlib.sha256(inst.ranges.tobytes()).hexdigest()}))
"""


@pytest.mark.parametrize("world", WORLDS)
def test_same_seed_same_instance_across_processes(world, request):
    import hashlib

    from harness.spec.config import DatasetSpec

    from harness.spec.suite import resolve_dataset
    from harness.sensing.instance import render_instance

    dimension = 2 if 2 in registry.resolve("world", world).dimensions else 3
    recorded = request.getfixturevalue("recorded_desk") if world == "tum_rgbd" else None
    params = world_params(world, recorded)
    ds = resolve_dataset(DatasetSpec(name="x", world=world, test=1, dimension=dimension, params=params), None)
    here = render_instance(ds, 11)
    out = subprocess.run([sys.executable, "-c", _CHILD, world, str(dimension), json.dumps(params)], capture_output=True, text=True, cwd=ROOT,
                         check=True)
    there = json.loads(out.stdout.strip().splitlines()[-1])
    assert there["scene"] == here.scene_fingerprint
    assert there["covered"] == hashlib.sha256(here.covered.tobytes()).hexdigest()
    assert there["ranges"] == hashlib.sha256(np.ascontiguousarray(here.ranges).tobytes()).hexdigest()


def test_worlds_vary_with_seed():
    from harness.spec.config import DatasetSpec
    from harness.spec.suite import resolve_dataset
    from harness.sensing.instance import make_scene

    ds = resolve_dataset(DatasetSpec(name="x", world="blocks", test=1), None)
    prints = {make_scene(ds, seed).fingerprint() for seed in range(6)}
    assert len(prints) == 6


def test_parallel_lines_are_parallel_and_inside_the_map():
    from harness.spec.config import DatasetSpec
    from harness.spec.suite import resolve_dataset
    from harness.sensing.instance import make_scene

    ds = resolve_dataset(DatasetSpec(name="x", world="parallel_lines", test=1), None)
    for seed in range(10):
        scene = make_scene(ds, seed)
        a, b = scene.targets
        assert a.yaw == b.yaw
        for body in (a, b):
            vertices = body.mesh().vertices
            assert np.all(np.abs(vertices[:, :2]) <= 5.0 + 1e-6)
