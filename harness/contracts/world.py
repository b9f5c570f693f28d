"""The world-generator plug-in contract (public API). `harness.checks.check_world` is the
checker every registered world must pass."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from pydantic import BaseModel


@dataclass(frozen=True)
class Recording:
    """What a recorded world (`WorldGenerator.record`) hands the harness instead of a scene
    to render: per node the pose and the measured ranges, and the surface points whose
    voxels are the coverage target.

    `rotations` are camera-to-world in the harness's sensor frame (OpenGL: x right, y up,
    looking along -z); `directions` (R, 3) unit rays in that frame; `ranges` (n, R) metres
    along each ray; `hit` (n, R) whether the ray measured a surface (a ray without one,
    e.g. a depth pixel of 0, carries no information: give it range 0). `scene` gives the
    workspace (its bodies may be empty) and `meta` for pictures."""

    scene: object
    positions: np.ndarray
    rotations: np.ndarray
    directions: np.ndarray
    ranges: np.ndarray
    hit: np.ndarray
    max_range: float
    image_shape: tuple
    surface_points: np.ndarray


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
    inputs: Callable | None = None  # (params: dict) -> the files it reads; their contents key its instances
    record: Callable | None = None  # (rng, params, dimension, sensor: dict, voxel_size) -> Recording

    def __post_init__(self):
        """Validated when the plug-in module builds it: a wrong declaration fails its import
        with one line naming the field (scikit-learn's style)."""
        def wrong(name, expected, got):
            raise ValueError(f"The {name!r} field of WorldGenerator must be {expected}. Got {got!r:.120} instead.")

        if not callable(self.generate):
            wrong("generate", "a function generate(rng, params, dimension) -> Scene", self.generate)
        if not (isinstance(self.Params, type) and issubclass(self.Params, BaseModel)):
            wrong("Params", "a pydantic model class (e.g. a subclass of harness.contracts.params.Params)", self.Params)
        for name, kind in (("pose_graph", dict), ("voxel_size", (int, float))):
            value = getattr(self, name)
            if not (isinstance(value, dict) and value and set(value) <= {2, 3}
                    and all(isinstance(v, kind) and not isinstance(v, bool) for v in value.values())):
                example = "{3: {'kind': 'dome', 'n': 40}, 2: {...}}" if name == "pose_graph" else "{3: 0.05, 2: 0.05}"
                wrong(name, f"a dict keyed by dimension (2, 3), e.g. {example}", value)
        if self.extent is not None and not callable(self.extent):
            wrong("extent", "None or a function extent(params, dimension) -> (x, y, z)", self.extent)
        if self.record is not None and not callable(self.record):
            wrong("record", "None or a function record(rng, params, dimension, sensor, voxel_size) -> Recording", self.record)
        if self.inputs is not None and not callable(self.inputs):
            wrong("inputs", "None or a function inputs(params) -> list of file paths", self.inputs)

    @property
    def dimensions(self) -> tuple[int, ...]:
        """The dimensions this world declares defaults for."""
        return tuple(sorted(set(self.pose_graph) & set(self.voxel_size)))
