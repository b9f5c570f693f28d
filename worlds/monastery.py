"""Samurai monastery: pybullet_data's building-scale scene (about 125k triangles, 124 x
121 x 30 m), a region of it per seed; the large-scene case.

The whole mesh is loaded (every render pays for all of it); the workspace, the voxel grid
and the pose graph cover one `region` x `region` square of it, drawn per seed among those
that hold at least `min_faces` triangles. The building is the target."""

from __future__ import annotations

import functools

import numpy as np
from pydantic import Field

from harness import Body, Params as StrictParams, PYBULLET_DATA, raw_mesh, Scene, WorldGenerator

MESH = PYBULLET_DATA + "samurai_monastry.obj"
UP = "y"
COLOUR = (0.75, 0.62, 0.45, 1.0)


class Params(StrictParams):
    region: float = Field(8.0, ge=2.0, le=120.0, description="side of the square region, metres")
    floor: float = Field(2.5, ge=0.0, le=30.0, description="bottom of the workspace above the mesh's lowest "
                                                           "point, metres (the courtyards' level)")
    height: float = Field(6.0, ge=1.0, le=30.0, description="height of the workspace above the floor, metres")
    scale: float = Field(1.0, gt=0.0, le=10.0, description="metres per mesh unit")
    min_faces: int = Field(500, ge=0, le=100_000, description="a region holds at least this many triangles "
                                                              "(2D: a tenth of it cut by the laser plane)")
    slice_height: float = Field(1.5, gt=0.0, le=30.0, description="2D: laser plane height above the floor, metres")


@functools.lru_cache(maxsize=4)
def _face_boxes(scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Per face: centroid (F, 3) and z range (F, 2), metres, lowest point at z = 0."""
    mesh = raw_mesh(MESH, UP)
    corners = mesh.triangles * scale
    corners[:, :, 2] -= mesh.bounds[0, 2] * scale
    return corners.mean(axis=1), np.stack([corners[:, :, 2].min(1), corners[:, :, 2].max(1)], -1)


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    raw = raw_mesh(MESH, UP)
    size = tuple(float(e) for e in raw.extents * params.scale)
    half = params.region / 2
    centres, z_range = _face_boxes(params.scale)
    floor, top = params.floor, params.floor + params.height
    plane = floor + min(params.slice_height, params.height)
    if dimension == 2:
        counted, needed = (z_range[:, 0] <= plane) & (z_range[:, 1] >= plane), params.min_faces / 10
    else:
        counted, needed = (centres[:, 2] >= floor) & (centres[:, 2] <= top), params.min_faces
    limit = np.maximum(np.asarray(size[:2]) / 2 - half, 0.0)
    for _ in range(200):  # deterministic in rng; the last draw is kept if none qualifies
        centre = rng.uniform(-limit, limit)
        inside = counted & np.all(np.abs(centres[:, :2] - centre) <= half, axis=1)
        if inside.sum() >= needed:
            break
    cx, cy = float(centre[0]), float(centre[1])
    building = Body("mesh", size, (0.0, 0.0, size[2] / 2), 0.0, role="target", color=COLOUR,
                    mesh_file=MESH, mesh_up=UP)
    lo, hi = (cx - half, cy - half, floor), (cx + half, cy + half, top)
    scene = Scene((building,), lo, hi, meta={"focus": (cx, cy, floor + min(1.5, params.height / 2)),
                                             "region": [cx, cy]})
    if dimension == 2:
        scene = scene.slice_2d(plane_height=plane)
    return scene


def extent(params: dict, dimension: int):
    p = Params(**params)
    return (p.region, p.region, p.height)


WORLD = WorldGenerator(
    generate=generate, Params=Params, extent=extent,
    pose_graph={3: {"kind": "uniform", "n": 60, "look": "random"},
                2: {"kind": "uniform", "n": 60, "look": "random"}},
    voxel_size={3: 0.1, 2: 0.1},
    description=__doc__.splitlines()[0],
)
