"""Coverage on a hand-built scene: one box, known poses, known covered surface voxels."""

import numpy as np
import pytest

from harness.spec.config import PoseGraphSpec, ResolvedDataset, ProblemSpec
from harness.sensing.instance import render_instance
from harness.contracts.scene import Body, Scene
from harness.sensing.voxels import Grid, surface_voxels, unpack_bits
from harness import registry
from harness.contracts.world import WorldGenerator
from pydantic import BaseModel

# a 0.4 m cube centred at the origin; voxel boundaries at -0.55 + 0.1 k, so each face lies
# strictly inside one layer of voxels (index 0.5 / 0.1 -> layers 1 and 5 for x = -0.2, 0.2)
CUBE = Scene((Body("box", (0.4, 0.4, 0.4), (0.0, 0.0, 0.0), role="target"),), (-0.55, -0.55, -0.55), (0.55, 0.55, 0.55))


class _NoParams(BaseModel):
    pass


def _cube_world(rng, params, dimension):
    return CUBE


registry.register("world", "_test_cube", "tests.harness.sensing.test_coverage:CUBE_WORLD", "test cube")
CUBE_WORLD = WorldGenerator(generate=_cube_world, Params=_NoParams, pose_graph={3: {}})


def _ijk(grid, linear):
    ny, nz = grid.shape[1], grid.shape[2]
    return np.stack([linear // (ny * nz), (linear // nz) % ny, linear % nz], -1)


def test_surface_voxels_of_cube_are_its_shell():
    grid = Grid.for_scene(CUBE, 0.1)
    assert grid.shape == (11, 11, 11)
    ijk = _ijk(grid, surface_voxels([CUBE.bodies[0].mesh()], grid))
    inside = np.all((ijk >= 3) & (ijk <= 7), axis=1)
    on_shell = np.any((ijk == 3) | (ijk == 7), axis=1)
    assert np.all(inside & on_shell)
    assert len(ijk) == 5**3 - 3**3  # the 5x5x5 block of voxels minus its 3x3x3 interior


def test_each_pose_covers_exactly_the_face_it_sees():
    spec = PoseGraphSpec(kind="grid", counts=(1, 1, 1))  # unused: explicit poses below
    dataset = ResolvedDataset(name="cube", world="_test_cube", params={}, dimension=3, pose_graph=spec,
                              voxel_size=0.1, sensor={"kind": "depth_camera", "width": 160, "height": 120,
                                                      "fov": 40.0, "near": 0.05, "far": 6.0},
                              problem=ProblemSpec(T=1), train=0, test=1)
    from harness.sensing.posegraph import PoseGraph, look_at

    eyes = np.array([[2.0, 0, 0], [-2.0, 0, 0], [0, 0, 2.0], [2.0, 2.0, 0.0]])
    poses = PoseGraph(eyes, np.array([look_at(e, np.zeros(3)) for e in eyes]), 0)
    instance = render_instance(dataset, seed=0, graph=poses)
    covered = unpack_bits(instance.covered, instance.n_surface)
    ijk = _ijk(instance.grid, instance.surface)
    expected = [ijk[:, 0] == 7, ijk[:, 0] == 3, ijk[:, 2] == 7, (ijk[:, 0] == 7) | (ijk[:, 1] == 7)]
    for node, face in enumerate(expected):
        np.testing.assert_array_equal(covered[node], face, err_msg=f"node {node}")
    assert instance.visible_count == int((expected[0] | expected[1] | expected[2] | expected[3]).sum())
    assert instance.target_hit_in_surface == 1.0


@pytest.mark.parametrize("world, dimension", [("office_desk", 3), ("forest", 3), ("forest", 2), ("blocks", 3),
                                              ("parallel_lines", 2)])
def test_compiled_surface_voxels_equal_the_trimesh_reference(world, dimension):
    from harness.spec.config import DatasetSpec
    from harness.sensing.instance import make_scene
    from harness.sensing.voxels import surface_voxels_reference
    from harness.spec.suite import resolve_dataset

    dataset = resolve_dataset(DatasetSpec(name="x", world=world, dimension=dimension, test=1), None)
    for seed in (0, 1):
        scene = make_scene(dataset, seed)
        grid = Grid.for_scene(scene, dataset.voxel_size)
        meshes = [b.mesh() for b in scene.targets]
        np.testing.assert_array_equal(surface_voxels(meshes, grid), surface_voxels_reference(meshes, grid))
