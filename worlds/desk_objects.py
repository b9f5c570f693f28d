"""Office desk with real meshes: the paper's desk, its objects drawn from the meshes that
ship with pybullet_data (mug, duck, teddy, bunny, toys; or the 1,000 random_urdfs
objects), scaled to desk size and placed without overlap; the objects are the targets."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from harness import (
    Body,
    check_min_max,
    mesh_extents,
    Params as StrictParams,
    PYBULLET_DATA,
    Range,
    Scene,
    WorldGenerator,
)

from ._common import CLUTTER_COLOUR, colour, place_without_overlap
from ._meshes import POOLS
from .office_desk import desk_bodies


class Params(StrictParams):
    pool: Literal["pybullet", "random_urdfs", "all"] = Field(
        "pybullet", description="pybullet: 11 named objects (mug, duck, teddy, bunny, toys); random_urdfs: "
                                "pybullet_data's 1,000 random objects; all: both")
    min_objects: int = Field(3, ge=1, le=40)
    max_objects: int = Field(8, ge=1, le=40)
    object_size: Range = Field((0.08, 0.25), description="largest extent of an object, metres [low, high]")
    desk_width: float = Field(1.2, gt=0.3, le=4.0, description="metres along x")
    desk_depth: float = Field(0.7, gt=0.3, le=3.0, description="metres along y")
    desk_height: float = Field(0.74, gt=0.2, le=1.5)

    @model_validator(mode="after")
    def _ordered(self):
        check_min_max(self.min_objects, self.max_objects, "min_objects", "max_objects")
        return self


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    width, depth, height = params.desk_width, params.desk_depth, params.desk_height
    bodies = desk_bodies(width, depth, height)
    pool = POOLS[params.pool]
    count = int(rng.integers(params.min_objects, params.max_objects + 1))
    placed = []
    lo, hi = (-width / 2, -depth / 2), (width / 2, depth / 2)
    for _ in range(count):
        name, up = pool[int(rng.integers(len(pool)))]
        mesh_file = PYBULLET_DATA + name
        extents = mesh_extents(mesh_file, up)
        size = tuple(float(e) for e in extents * (rng.uniform(*params.object_size) / extents.max()))
        yaw = float(rng.uniform(0, 2 * np.pi))
        radius = float(np.hypot(size[0], size[1]) / 2)
        spot = place_without_overlap(rng, radius, lo, hi, placed)
        if spot is None:
            continue
        placed.append((*spot, radius))
        bodies.append(Body("mesh", size, (float(spot[0]), float(spot[1]), height + size[2] / 2), yaw,
                           role="target", color=colour(rng), mesh_file=mesh_file, mesh_up=up))
    for _ in range(int(rng.integers(0, 3))):  # clutter on the floor, as on the primitive desk
        side = rng.choice([-1, 1])
        bodies.append(Body("box", (0.3, 0.3, 0.4), (float(rng.uniform(-0.7, 0.7)), float(side * (depth / 2 + 0.35)), 0.2),
                           float(rng.uniform(0, np.pi)), role="clutter", color=CLUTTER_COLOUR))
    scene = Scene(tuple(bodies), (-width / 2 - 0.6, -depth / 2 - 0.8, 0.0),
                  (width / 2 + 0.6, depth / 2 + 0.8, height + 0.7), meta={"focus": (0.0, 0.0, height + 0.1)})
    if dimension == 2:  # the laser just above the desk top slices the objects
        scene = scene.slice_2d(plane_height=height + 0.03)
    return scene


def extent(params: dict, dimension: int):
    p = Params(**params)
    return (p.desk_width + 1.2, p.desk_depth + 1.6, p.desk_height + 0.7)


WORLD = WorldGenerator(
    generate=generate, Params=Params, extent=extent,
    pose_graph={3: {"kind": "dome", "n": 40, "radius": 1.3, "elevation": (20.0, 65.0)},
                2: {"kind": "uniform", "n": 60, "look": "centre"}},
    voxel_size={3: 0.025, 2: 0.02},
    description=__doc__.splitlines()[0],
)
