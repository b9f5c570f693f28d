"""The world-generator plug-in contract (public API). `harness.checks.check_world` is the
checker every registered world must pass."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from pydantic import BaseModel


@dataclass(frozen=True)
class WorldGenerator:
    """A registered world: `generate(rng, params, dimension) -> Scene` plus its parameter
    schema and the defaults a dataset inherits (pose graph, voxel size) per dimension."""

    generate: Callable
    Params: type[BaseModel]
    pose_graph: dict[int, dict] = field(default_factory=dict)
    voxel_size: dict[int, float] = field(default_factory=lambda: {3: 0.05, 2: 0.05})
    description: str = ""
    extent: Callable | None = None  # (params: dict, dimension) -> workspace size (x, y, z), metres
