"""`export-tum`: a world rendered along its pose graph as a TUM RGB-D sequence, so that
the recorded-world path (loader, fusion, "train on synthetic, test on recorded") can be
exercised and compared against known geometry."""

from __future__ import annotations

import math

from pathlib import Path

import numpy as np

from ..spec.config import ResolvedDataset
from ..errors import ConfigError
from ..files import atomic_path
from ..seeding import derive_seed, generator
from . import tum
from .instance import make_pose_graph, make_scene
from .sensors import Open3DScene

FRAME_RATE = 30.0  # Hz: frame i is stamped START + i / FRAME_RATE
START = 1_000_000_000.0  # seconds, a plausible epoch time like the TUM recordings'


def tour(positions: np.ndarray, start: int) -> list[int]:
    """Nodes in nearest-neighbour order from `start` (the camera's path through the graph)."""
    left = set(range(len(positions))) - {start}
    order = [start]
    while left:
        rest = np.fromiter(left, int)
        nxt = int(rest[np.argmin(np.linalg.norm(positions[rest] - positions[order[-1]], axis=1))])
        order.append(nxt)
        left.remove(nxt)
    return order


def kinect_sigma(depth: np.ndarray) -> np.ndarray:
    """Axial noise (metres) of a Kinect-class depth camera at `depth` metres (Nguyen, Izadi
    and Lovell 2012: 0.0012 + 0.0019 (z - 0.4)^2)."""
    return 0.0012 + 0.0019 * (depth - 0.4) ** 2


def export_tum(dataset: ResolvedDataset, seed: int, poses: int, out: Path, intrinsics=tum.INTRINSICS["fr1"],
               shape=(480, 640), far: float | None = None, noise: str = "none") -> Path:
    """Write the world `seed` of `dataset`, seen from `poses` nodes of its pose graph (in
    nearest-neighbour order), as a TUM folder `out` (atomically: all of it or nothing).
    Depth is cast exactly through the pinhole `intrinsics` (Open3D), metres x 5000.
    `noise="kinect"` adds axial Gaussian noise (`kinect_sigma`) and drops 1% of the pixels,
    drawn from the world seed (the same command writes the same files)."""
    if dataset.dimension != 3:
        raise ValueError("export-tum writes depth images: it needs a 3D world")
    scene = make_scene(dataset, seed)
    spec = dataset.pose_graph
    if spec.kind != "grid":
        spec = spec.model_copy(update={"n": int(poses), "start": 0})
    graph = make_pose_graph(spec, scene, seed)
    order = tour(graph.positions, graph.start)[:poses]
    far = float(far if far is not None else dataset.sensor.get("far", 4.0))
    rows, cols = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    directions, norm = tum.ray_directions(intrinsics, rows.reshape(-1).astype(float), cols.reshape(-1).astype(float))
    caster = Open3DScene(scene)
    rng = generator(derive_seed(seed, "export-noise"))
    colours = np.array([b.color[:3] for b in scene.bodies] + [(0.0, 0.0, 0.0)])
    depths, rgbs = [], []
    for node in order:
        world_dirs = directions @ graph.rotations[node].T
        distance, body = caster.cast(np.broadcast_to(graph.positions[node], world_dirs.shape), world_dirs)
        depth = np.where(np.isfinite(distance), distance / norm, 0.0)
        depth[depth > far] = 0.0
        if noise == "kinect":
            measured = depth > 0
            depth[measured] += rng.normal(0.0, 1.0, int(measured.sum())) * kinect_sigma(depth[measured])
            depth[rng.random(depth.shape) < 0.01] = 0.0
            depth[(depth > far) | (depth < 0)] = 0.0
        body = np.where(depth > 0, body, -1)
        shade = np.where(depth > 0, 1.0 - 0.5 * depth / far, 0.0)[:, None]
        rgbs.append((colours[body] * shade * 255).astype(np.uint8).reshape(*shape, 3))
        depths.append(depth.reshape(shape))
    caster.close()
    stamps = START + np.arange(len(order)) / FRAME_RATE
    out = Path(out)
    with atomic_path(out, directory=True) as tmp:
        tum.write_sequence(tmp, stamps, graph.positions[order], graph.rotations[order], depths, rgbs, intrinsics)
    return out


def parse_intrinsics(text: str) -> tuple[float, float, float, float]:
    """`--intrinsics`: fr1, fr2, fr3 or 'fx,fy,cx,cy'."""
    if text in tum.INTRINSICS:
        return tum.INTRINSICS[text]
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 4 or not all(math.isfinite(v) for v in values) or min(values[:2]) <= 0:
        raise ConfigError("--intrinsics", "must be fr1, fr2, fr3 or 'fx,fy,cx,cy': finite numbers, positive focal "
                                          "lengths", text)
    return values


def export_command(world: str, params: dict, seed: int, poses: int, intrinsics: str, noise: str, output: Path) -> Path:
    """`harness export-tum`: arguments checked (one-line errors), then `export_tum`."""
    from .. import registry
    from ..spec.config import DatasetSpec
    from ..spec.suite import resolve_dataset

    if seed < 0:
        raise ConfigError("--seed", "must be a non-negative integer", seed)
    if not 2 <= poses <= 5000:
        raise ConfigError("--poses", "must be between 2 and 5000", poses)
    camera = parse_intrinsics(intrinsics)
    if output.exists():
        raise ConfigError("-o", "already exists (give a new folder)", str(output))
    dataset = resolve_dataset(DatasetSpec(name="export", world=world, params=params, dimension=3, test=1),
                              None, where="export")
    if registry.resolve("world", dataset.world).record is not None:
        raise ConfigError("world", "is a recorded world already (nothing to render)", world)
    return export_tum(dataset, seed, poses, output, camera, noise=noise)
