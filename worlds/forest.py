"""Poisson forest: tree count ~ Poisson(density x area); trunks are cylinders with random
radius and height (the targets), with optional spherical crowns."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from harness import Body, Params as StrictParams, Range, Scene, WorldGenerator

from ._common import SUPPORT_COLOUR, place_without_overlap

TRUNK_COLOUR = (0.45, 0.30, 0.15, 1)
CROWN_COLOUR = (0.20, 0.55, 0.25, 1)


class Params(StrictParams):
    size: float = Field(8.0, gt=1.0, le=200.0, description="side of the square map, metres")
    density: float = Field(0.12, gt=0.0, le=2.0, description="trees per square metre")
    radius: Range = (0.08, 0.25)
    height: Range = (1.5, 3.0)
    crowns: bool = True
    clearing: float = Field(1.2, ge=0.0, description="tree-free radius around the centre, metres")


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    half = params.size / 2
    count = max(1, int(rng.poisson(params.density * params.size**2)))
    bodies = [Body("box", (params.size, params.size, 0.05), (0.0, 0.0, -0.025), role="support", color=SUPPORT_COLOUR)]
    placed = []
    for _ in range(count):
        radius = float(rng.uniform(*params.radius))
        height = float(rng.uniform(*params.height))
        spot = place_without_overlap(rng, radius, (-half, -half), (half, half), placed, gap=0.3,
                                     accept=lambda x, y: np.hypot(x, y) > params.clearing)
        if spot is None:
            continue
        placed.append((*spot, radius))
        x, y = float(spot[0]), float(spot[1])
        bodies.append(Body("cylinder", (radius, height), (x, y, height / 2), role="target", color=TRUNK_COLOUR))
        if params.crowns and dimension == 3:
            bodies.append(Body("sphere", (radius * 3.5,), (x, y, height + radius * 2.5), role="clutter",
                               color=CROWN_COLOUR))
    top = params.height[1] + 1.0
    scene = Scene(tuple(bodies), (-half, -half, 0.0), (half, half, top), meta={"focus": (0.0, 0.0, 1.0)})
    if dimension == 2:
        scene = scene.to_2d(wall_height=1.0, plane_height=0.5)
    return scene


def extent(params: dict, dimension: int):
    p = Params(**params)
    return (p.size, p.size, p.height[1] + 1.0)


WORLD = WorldGenerator(
    generate=generate, Params=Params, extent=extent,
    pose_graph={3: {"kind": "uniform", "n": 60, "lo": (-3.0, -3.0, 1.0), "hi": (3.0, 3.0, 1.6), "look": "random"},
                2: {"kind": "uniform", "n": 100, "lo": (-3.5, -3.5, 0.5), "hi": (3.5, 3.5, 0.5), "look": "random"}},
    voxel_size={3: 0.1, 2: 0.05},
    description=__doc__.splitlines()[0],
)
