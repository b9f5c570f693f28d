"""An example world plug-in: round pillars (the targets) scattered on a floor, in 3D or,
extruded, in 2D. Register it by listing this module under `plugins:` in a suite."""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from harness import Body, check_min_max, Params as StrictParams, Range, register, Scene, WorldGenerator


class Params(StrictParams):
    size: float = Field(6.0, gt=1.0, le=50.0, description="side of the square floor, metres")
    min_pillars: int = Field(3, ge=1, le=50)
    max_pillars: int = Field(8, ge=1, le=50)
    radius: Range = (0.1, 0.3)
    height: Range = (0.8, 2.0)

    @model_validator(mode="after")
    def _ordered(self):
        check_min_max(self.min_pillars, self.max_pillars, "min_pillars", "max_pillars")
        return self


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    """Deterministic in `rng` (the only source of randomness); 2D: `Scene.to_2d()`."""
    half = params.size / 2
    bodies = [Body("box", (params.size, params.size, 0.05), (0.0, 0.0, -0.025), role="support")]
    for _ in range(int(rng.integers(params.min_pillars, params.max_pillars + 1))):
        radius, height = float(rng.uniform(*params.radius)), float(rng.uniform(*params.height))
        x, y = (float(v) for v in rng.uniform(-half + 0.5, half - 0.5, size=2))
        bodies.append(Body("cylinder", (radius, height), (x, y, height / 2), role="target",
                           color=(0.3, 0.5, 0.9, 1.0)))
    scene = Scene(tuple(bodies), (-half, -half, 0.0), (half, half, params.height[1] + 0.5),
                  meta={"focus": (0.0, 0.0, 0.6)})
    return scene.to_2d(wall_height=1.0, plane_height=0.5) if dimension == 2 else scene


WORLD = WorldGenerator(
    generate=generate, Params=Params,
    # the defaults a dataset inherits, per dimension
    pose_graph={3: {"kind": "dome", "n": 30, "radius": 4.0, "elevation": (15.0, 60.0)},
                2: {"kind": "uniform", "n": 40, "lo": (-2.8, -2.8, 0.5), "hi": (2.8, 2.8, 0.5), "look": "random"}},
    voxel_size={3: 0.1, 2: 0.05},
    description="round pillars on a floor (example plug-in)",
)

register("world", "pillars", "pillars:WORLD", WORLD.description)
