"""A mesh from a file, or one per seed from a folder of them (OBJ, PLY, STL, GLB, OFF:
whatever trimesh reads), scaled to a given size on a ground plane, seen from a dome.

`path` is a file or a folder (its mesh files, not sub-folders, sorted by name; a seed
draws one); a relative path is taken from the suite file's folder. Every file is read
once when the suite is loaded, so a missing, unreadable or empty one is an error naming
it before anything runs. The mesh is the target; the ground is a support."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from harness import (
    Body,
    DataError,
    InputPath,
    mesh_extents,
    mesh_files,
    MESH_SUFFIXES,
    Params as StrictParams,
    Scene,
    WorldGenerator,
)

from ._common import SUPPORT_COLOUR, TARGET_COLOURS

MARGIN = 0.6  # workspace margin around the object, in object sizes


class Params(StrictParams):
    path: InputPath = Field(description="a mesh file, or a folder of mesh files (one drawn per seed)")
    size: float = Field(0.3, gt=0.0, le=100.0, description="largest extent of the mesh once scaled, metres")
    up: Literal["z", "y", "x"] = Field("z", description="the file's up axis (glTF/GLB and many OBJ files: y)")
    slice_height: float = Field(0.5, gt=0.0, lt=1.0, description="2D: height of the laser plane, as a share "
                                                                  "of the mesh's height")
    ground: bool = Field(True, description="a ground plane (support) under the mesh")

    @model_validator(mode="after")
    def _readable(self):
        for file in files(self.path):
            try:  # the cached loader generate() uses: a worker validating params reads each file once
                mesh_extents(str(file), self.up)
            except DataError as exc:  # a one-line error naming the file, at the params' place
                raise ValueError(str(exc)) from None
        return self


def files(path: str) -> list[Path]:
    """The mesh files a `path` stands for (one file, or a folder's mesh files)."""
    path = Path(path)
    if path.is_dir():
        found = mesh_files(path)
        if not found:
            raise ValueError(f"{path}: the folder holds no mesh file ({', '.join(MESH_SUFFIXES)})")
        return found
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"{path}: not a mesh file name (expected one of {', '.join(MESH_SUFFIXES)})")
    return [path]


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    candidates = files(params.path)
    mesh_file = str(candidates[int(rng.integers(len(candidates)))])
    extents = mesh_extents(mesh_file, params.up)
    yaw = float(rng.uniform(0, 2 * np.pi))
    size = tuple(float(e) for e in extents * (params.size / extents.max()))
    radius = float(np.hypot(size[0], size[1]) / 2)  # the footprint under any yaw
    half = radius + MARGIN * params.size
    bodies = [Body("mesh", size, (0.0, 0.0, size[2] / 2), yaw, role="target",
                   color=TARGET_COLOURS[int(rng.integers(len(TARGET_COLOURS)))], mesh_file=mesh_file,
                   mesh_up=params.up)]
    if params.ground:
        bodies.append(Body("box", (2 * half, 2 * half, 0.02), (0.0, 0.0, -0.01), role="support", color=SUPPORT_COLOUR))
    scene = Scene(tuple(bodies), (-half, -half, 0.0), (half, half, size[2] + MARGIN * params.size),
                  meta={"focus": (0.0, 0.0, size[2] / 2), "mesh_file": mesh_file})
    if dimension == 2:
        scene = scene.slice_2d(plane_height=params.slice_height * size[2])
    return scene


def extent(params: dict, dimension: int):
    size = float(params.get("size", 0.3))
    return (2 * (0.71 + MARGIN) * size, 2 * (0.71 + MARGIN) * size, (1 + MARGIN) * size)


def inputs(params: dict) -> list[Path]:
    return files(params["path"])


WORLD = WorldGenerator(
    generate=generate, Params=Params, extent=extent, inputs=inputs,
    pose_graph={3: {"kind": "dome", "n": 40, "elevation": (15.0, 60.0)},
                2: {"kind": "uniform", "n": 40, "look": "centre"}},
    voxel_size={3: 0.01, 2: 0.01},
    description=__doc__.splitlines()[0],
)
