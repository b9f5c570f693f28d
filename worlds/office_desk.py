"""Office desk: a desk (top + legs) with 3-10 random objects on it; the objects are the
targets (the paper's 3D office desk)."""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from harness import Body, check_min_max, Params as StrictParams, Scene, WorldGenerator

from ._common import CLUTTER_COLOUR, SUPPORT_COLOUR, colour, footprint_radius, place_without_overlap


class Params(StrictParams):
    min_objects: int = Field(3, ge=1, le=40)
    max_objects: int = Field(10, ge=1, le=40)
    desk_width: float = Field(1.2, gt=0.3, le=4.0, description="metres along x")
    desk_depth: float = Field(0.7, gt=0.3, le=3.0, description="metres along y")
    desk_height: float = Field(0.74, gt=0.2, le=1.5)

    @model_validator(mode="after")
    def _ordered(self):
        check_min_max(self.min_objects, self.max_objects, "min_objects", "max_objects")
        return self


def _random_object(rng):
    kind = rng.choice(["box", "cylinder", "monitor", "mug"])
    if kind == "box":
        return "box", (rng.uniform(0.08, 0.3), rng.uniform(0.08, 0.3), rng.uniform(0.05, 0.3))
    if kind == "cylinder":
        return "cylinder", (rng.uniform(0.03, 0.08), rng.uniform(0.1, 0.35))
    if kind == "monitor":
        return "box", (rng.uniform(0.35, 0.6), rng.uniform(0.03, 0.06), rng.uniform(0.25, 0.4))
    return "cylinder", (rng.uniform(0.035, 0.05), rng.uniform(0.08, 0.12))


def desk_bodies(width: float, depth: float, height: float, top: float = 0.04) -> list[Body]:
    """The desk: its top and four legs (supports)."""
    bodies = [Body("box", (width, depth, top), (0.0, 0.0, height - top / 2), role="support", color=SUPPORT_COLOUR)]
    for sx in (-1, 1):
        for sy in (-1, 1):
            bodies.append(Body("box", (0.05, 0.05, height - top),
                               (sx * (width / 2 - 0.05), sy * (depth / 2 - 0.05), (height - top) / 2),
                               role="support", color=SUPPORT_COLOUR))
    return bodies


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    width, depth, height = params.desk_width, params.desk_depth, params.desk_height
    bodies = desk_bodies(width, depth, height)
    count = int(rng.integers(params.min_objects, max(params.min_objects, params.max_objects) + 1))
    placed = []
    lo, hi = (-width / 2, -depth / 2), (width / 2, depth / 2)
    for _ in range(count):
        shape, size = _random_object(rng)
        yaw = float(rng.uniform(0, np.pi))
        radius = footprint_radius(shape, size)
        spot = place_without_overlap(rng, radius, lo, hi, placed)
        if spot is None:
            continue
        placed.append((*spot, radius))
        z = height + (size[2] if shape == "box" else size[1]) / 2
        bodies.append(Body(shape, tuple(float(s) for s in size), (float(spot[0]), float(spot[1]), z), yaw,
                           role="target", color=colour(rng)))
    # a few pieces of clutter on the floor around the desk
    for _ in range(int(rng.integers(0, 3))):
        side = rng.choice([-1, 1])
        bodies.append(Body("box", (0.3, 0.3, 0.4), (float(rng.uniform(-0.7, 0.7)), float(side * (depth / 2 + 0.35)), 0.2),
                           float(rng.uniform(0, np.pi)), role="clutter", color=CLUTTER_COLOUR))
    lo3 = (-width / 2 - 0.6, -depth / 2 - 0.8, 0.0)
    hi3 = (width / 2 + 0.6, depth / 2 + 0.8, height + 0.7)
    scene = Scene(tuple(bodies), lo3, hi3, meta={"focus": (0.0, 0.0, height + 0.1)})
    if dimension == 2:
        scene = scene.to_2d(wall_height=0.5, plane_height=0.25)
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
