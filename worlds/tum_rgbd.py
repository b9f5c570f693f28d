"""A recorded RGB-D sequence in the TUM format (e.g. rgbd_dataset_freiburg1_desk, the
paper's real desk): the recorded depth images are the measurements, |A| of its frames the
pose graph (a seed draws which), the surface fused from its frames the coverage target.

The pose graph is chosen here (`poses`, `subsample`), not by the dataset's `pose_graph`;
the dataset's sensor only clips the recorded depth to [near, far] (`downsample` sets the
resolution: every k-th pixel of the recording). Every surface the fused cloud holds
inside the workspace is a target (a recording has no object labels): give `workspace_lo`
and `workspace_hi` to keep only, say, the desk. 3D only."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from harness import (
    DataError,
    files_fingerprint,
    InputPath,
    Params as StrictParams,
    Recording,
    Scene,
    tum,
    WorldGenerator,
)

MARGIN = 0.1  # metres around the fused cloud's bounds


class Params(StrictParams):
    path: InputPath = Field(description="the sequence folder (depth.txt, groundtruth.txt, depth/*.png)")
    intrinsics: Literal["auto", "fr1", "fr2", "fr3"] | tuple[float, float, float, float] = Field(
        "auto", description="fr1/fr2/fr3, [fx, fy, cx, cy], or auto: the folder's intrinsics.txt, else the "
                            "freiburg number in its name")
    poses: int = Field(50, ge=2, le=5000, description="|A|: frames taken into the pose graph")
    subsample: Literal["farthest", "stride"] = Field("farthest", description="farthest-point (metres + 0.5 x "
                                                                             "radians between views) or even stride")
    downsample: int = Field(4, ge=1, le=64, description="use every k-th pixel in each direction")
    max_difference: float = Field(0.02, gt=0.0, le=1.0, description="seconds between a depth frame and its pose")
    fusion_frames: int = Field(150, ge=1, le=10_000, description="frames fused into the coverage target")
    workspace_lo: tuple[float, float, float] | None = None
    workspace_hi: tuple[float, float, float] | None = None

    @model_validator(mode="after")
    def _readable(self):
        try:
            seq = tum.open_sequence(Path(self.path), self.intrinsics, self.max_difference, min_frames=self.poses)
            tum.read_depth(seq.files[-1])
        except DataError as exc:  # one line naming the file, at the params' place
            raise ValueError(str(exc)) from None
        if (self.workspace_lo is None) != (self.workspace_hi is None):
            raise ValueError("give both workspace_lo and workspace_hi, or neither")
        if self.workspace_lo is not None and any(a >= b for a, b in zip(self.workspace_lo, self.workspace_hi)):
            raise ValueError("workspace_lo must be below workspace_hi on every axis")
        return self


def _intrinsics_key(params: Params):
    return tuple(params.intrinsics) if isinstance(params.intrinsics, (list, tuple)) else params.intrinsics


def _surface(params: Params, sensor: dict, voxel: float) -> np.ndarray:
    contents = files_fingerprint(inputs({"path": params.path}))  # a changed file is fused again
    return tum.fused_surface(params.path, _intrinsics_key(params), params.max_difference, params.fusion_frames,
                             voxel, float(sensor.get("far", 4.0)), float(sensor.get("near", 0.05)), contents)


def _workspace(params: Params, points: np.ndarray, positions: np.ndarray):
    if params.workspace_lo is not None:
        return tuple(params.workspace_lo), tuple(params.workspace_hi)
    if not len(points):
        points = positions
    lo, hi = np.percentile(points, 0.5, axis=0) - MARGIN, np.percentile(points, 99.5, axis=0) + MARGIN
    return tuple(float(v) for v in lo), tuple(float(v) for v in hi)


def record(rng: np.random.Generator, params: Params, dimension: int, sensor: dict, voxel_size: float) -> Recording:
    if dimension != 3:
        raise DataError("tum_rgbd: a recorded sequence is a 3D world (dimension: 3)")
    seq = tum.open_sequence(Path(params.path), params.intrinsics, params.max_difference, min_frames=params.poses)
    near, far = float(sensor.get("near", 0.05)), float(sensor.get("far", 4.0))
    chosen = tum.subsample(rng, seq.positions, seq.rotations, params.poses, params.subsample)
    rows, cols = tum.pixel_grid(seq.shape, params.downsample)
    directions, norm = tum.ray_directions(seq.intrinsics, rows, cols)
    ranges = np.zeros((len(chosen), len(rows)), np.float32)
    hit = np.zeros((len(chosen), len(rows)), bool)
    for k, frame in enumerate(chosen):
        image = tum.read_depth(seq.files[frame])
        if image.shape != seq.shape:
            raise DataError(f"{seq.files[frame]}: {image.shape[1]}x{image.shape[0]} pixels, the sequence's first "
                            f"depth image has {seq.shape[1]}x{seq.shape[0]}")
        depth = image[rows, cols].astype(np.float64) / tum.DEPTH_FACTOR
        valid = (depth >= near) & (depth <= far)
        ranges[k] = np.where(valid, depth * norm, 0.0)
        hit[k] = valid
    points = _surface(params, sensor, voxel_size / 3)  # finer than the grid: 98% of hits fall in its voxels
    lo, hi = _workspace(params, points, seq.positions)
    trajectory = seq.positions[:: max(1, len(seq.positions) // 1000)].round(4).tolist()
    scene = Scene((), lo, hi, meta={"trajectory": trajectory, "focus": tuple((np.add(lo, hi) / 2).tolist())})
    return Recording(scene=scene, positions=seq.positions[chosen], rotations=seq.rotations[chosen],
                     directions=directions, ranges=ranges, hit=hit, max_range=far,
                     image_shape=(len(np.unique(rows)), len(np.unique(cols))), surface_points=points)


def generate(rng: np.random.Generator, params: Params, dimension: int) -> Scene:
    """The workspace only (the world is its recording: see `record`)."""
    raise DataError("tum_rgbd is a recorded world: its instances are read by record(), not rendered")


def inputs(params: dict) -> list[Path]:
    folder = Path(params["path"])
    files = [folder / "depth.txt", folder / "groundtruth.txt"]
    if (folder / tum.INTRINSICS_FILE).is_file():
        files.append(folder / tum.INTRINSICS_FILE)
    _, rows = tum.read_list(folder / "depth.txt", 2)
    return files + [folder / row[0] for row in rows]


WORLD = WorldGenerator(
    generate=generate, Params=Params, inputs=inputs, record=record,
    pose_graph={3: {"kind": "uniform", "n": 50}},  # not used: `poses` and `subsample` choose the frames
    voxel_size={3: 0.04},
    description=__doc__.splitlines()[0],
)
