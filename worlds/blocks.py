"""Distributed blocks: rectangular blocks scattered around the periphery of the map
(the paper's dataset 2, information spread around)."""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from harness import Body, check_min_max, Params as StrictParams, Range, Scene, WorldGenerator

from ._common import colour, footprint_radius, place_without_overlap


class Params(StrictParams):
    size: float = Field(10.0, gt=1.0, le=200.0, description="side of the square map, metres")
    min_blocks: int = Field(6, ge=1, le=200)
    max_blocks: int = Field(12, ge=1, le=200)
    block_size: Range = (0.3, 1.2)
    height: Range = (0.5, 1.5)
    inner: float = Field(0.6, ge=0.0, lt=1.0, description="blocks lie beyond this share of the half-size")

    @model_validator(mode="after")
    def _ordered(self):
        check_min_max(self.min_blocks, self.max_blocks, "min_blocks", "max_blocks")
        return self


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    half = params.size / 2
    count = int(rng.integers(params.min_blocks, max(params.min_blocks, params.max_blocks) + 1))
    bodies, placed = [], []
    for _ in range(count):
        size = (float(rng.uniform(*params.block_size)), float(rng.uniform(*params.block_size)),
                float(rng.uniform(*params.height)))
        radius = footprint_radius("box", size)
        spot = place_without_overlap(rng, radius, (-half, -half), (half, half), placed, gap=0.2,
                                     accept=lambda x, y: max(abs(x), abs(y)) > params.inner * half)
        if spot is None:
            continue
        placed.append((*spot, radius))
        bodies.append(Body("box", size, (float(spot[0]), float(spot[1]), size[2] / 2),
                           float(rng.uniform(0, np.pi)), role="target", color=colour(rng)))
    scene = Scene(tuple(bodies), (-half, -half, 0.0), (half, half, params.height[1] + 0.5),
                  meta={"focus": (0.0, 0.0, 0.5)})
    if dimension == 2:
        scene = scene.to_2d(wall_height=1.0, plane_height=0.5)
    return scene


def extent(params: dict, dimension: int):
    p = Params(**params)
    return (p.size, p.size, p.height[1] + 0.5)


WORLD = WorldGenerator(
    generate=generate, Params=Params, extent=extent,
    pose_graph={3: {"kind": "uniform", "n": 60, "lo": (-3.5, -3.5, 1.2), "hi": (3.5, 3.5, 1.8), "look": "random"},
                2: {"kind": "uniform", "n": 100, "lo": (-4.0, -4.0, 0.5), "hi": (4.0, 4.0, 0.5), "look": "random"}},
    voxel_size={3: 0.1, 2: 0.1},
    description=__doc__.splitlines()[0],
)
