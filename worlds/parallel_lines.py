"""Parallel lines: a pair of parallel thin walls under a random affine transform
(rotation, translation, spacing, length); the paper's dataset 1, information
concentrated in one place."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from harness import Body, Params as StrictParams, Range, Scene, WorldGenerator

from ._common import TARGET_COLOURS


class Params(StrictParams):
    size: float = Field(10.0, gt=1.0, le=200.0, description="side of the square map, metres")
    length: Range = (3.0, 7.0)
    spacing: Range = (0.8, 2.5)
    thickness: float = Field(0.1, gt=0.0, le=2.0)
    height: float = Field(1.0, gt=0.0, le=20.0)


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    half = params.size / 2
    length = float(rng.uniform(*params.length))
    spacing = float(rng.uniform(*params.spacing))
    angle = float(rng.uniform(0, np.pi))
    reach = (length / 2 + spacing) * 1.05
    limit = max(0.0, half - reach)
    centre = rng.uniform(-limit, limit, size=2)
    normal = np.array([-np.sin(angle), np.cos(angle)])
    bodies = []
    for k, side in enumerate((-0.5, 0.5)):
        x, y = centre + side * spacing * normal
        bodies.append(Body("box", (length, params.thickness, params.height), (float(x), float(y), params.height / 2),
                           angle, role="target", color=TARGET_COLOURS[k]))
    scene = Scene(tuple(bodies), (-half, -half, 0.0), (half, half, params.height + 0.5),
                  meta={"focus": (0.0, 0.0, params.height / 2)})
    if dimension == 2:
        scene = scene.to_2d(wall_height=params.height, plane_height=params.height / 2)
    return scene


def extent(params: dict, dimension: int):
    p = Params(**params)
    return (p.size, p.size, p.height + 0.5)


WORLD = WorldGenerator(
    generate=generate, Params=Params, extent=extent,
    pose_graph={3: {"kind": "uniform", "n": 60, "lo": (-4.5, -4.5, 1.3), "hi": (4.5, 4.5, 2.0), "look": "random"},
                2: {"kind": "uniform", "n": 100, "lo": (-4.5, -4.5, 0.5), "hi": (4.5, 4.5, 0.5), "look": "random"}},
    voxel_size={3: 0.1, 2: 0.1},
    description=__doc__.splitlines()[0],
)
