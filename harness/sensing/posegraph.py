"""The pose graph `V`: n camera poses and a start node on a complete graph whose edge
cost is the Euclidean distance between positions. Orientation is a camera-to-world
rotation in the OpenGL camera convention (columns: right, up, back; the camera looks
along -z)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def look_at(eye: np.ndarray, target: np.ndarray, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera-to-world rotation (3, 3) for a camera at `eye` looking at `target`."""
    forward = np.asarray(target, float) - np.asarray(eye, float)
    forward /= np.linalg.norm(forward)
    up = np.asarray(up, float)
    if abs(forward @ up) > 0.999:  # looking straight up or down: pick another up
        up = np.array([0.0, 1.0, 0.0])
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    return np.stack([right, true_up, -forward], axis=1)


@dataclass(frozen=True)
class PoseGraph:
    """`positions` (n, 3) metres, `rotations` (n, 3, 3) camera-to-world, `start` index."""

    positions: np.ndarray
    rotations: np.ndarray
    start: int = 0

    @property
    def n(self) -> int:
        """The number of nodes |A|."""
        return len(self.positions)

    @property
    def distances(self) -> np.ndarray:
        """(n, n) Euclidean distances between node positions."""
        return distance_matrix(self.positions)


def distance_matrix(positions: np.ndarray) -> np.ndarray:
    """(n, n) Euclidean distances between `positions` (n, 3)."""
    delta = positions[:, None, :] - positions[None, :, :]
    return np.sqrt((delta**2).sum(-1))


def travelled(distances, nodes, steps: int) -> list[float]:
    """Metres travelled after each of `steps` steps t = 0..T along `nodes` (summed as an
    episode sums its travel, so the last is its `travel`; a step that did not move, where
    no node was feasible, adds nothing)."""
    out, total = [0.0], 0.0
    for a, b in zip(nodes[:-1], nodes[1:]):
        total += float(distances[a, b])
        out.append(total)
    return out + [total] * (steps - len(out))


def dome(centre, radius: float, n: int, elevation_deg=(15.0, 60.0), rings: int | None = None,
         look_at_point=None) -> PoseGraph:
    """`n` poses on rings of a hemisphere of `radius` around `centre`, looking at it."""
    centre = np.asarray(centre, float)
    look_at_point = centre if look_at_point is None else np.asarray(look_at_point, float)
    rings = rings or max(1, int(round(np.sqrt(n / 4))))
    lo, hi = np.radians(elevation_deg[0]), np.radians(elevation_deg[1])
    elevations = np.linspace(lo, hi, rings) if rings > 1 else np.array([(lo + hi) / 2])
    weights = np.cos(elevations)
    per_ring = np.maximum(1, np.floor(n * weights / weights.sum()).astype(int))
    per_ring[np.argmax(weights)] += n - per_ring.sum()
    positions, rotations = [], []
    for ring, (elevation, count) in enumerate(zip(elevations, per_ring)):
        offset = 0.5 * (ring % 2) * 2 * np.pi / count  # stagger rings
        for k in range(count):
            azimuth = 2 * np.pi * k / count + offset
            eye = centre + radius * np.array(
                [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
            )
            positions.append(eye)
            rotations.append(look_at(eye, look_at_point))
    return PoseGraph(np.array(positions), np.array(rotations), 0)


def _orient(positions, rng, look: str, target, planar: bool) -> np.ndarray:
    rotations = []
    for eye in positions:
        if look == "centre":
            aim = np.array(target, float)
            if planar:
                aim[2] = eye[2]
            if np.linalg.norm(aim - eye) < 1e-6:
                aim = eye + np.array([1.0, 0.0, 0.0])
        else:
            yaw = rng.uniform(0, 2 * np.pi)
            pitch = 0.0 if planar else rng.uniform(-0.6, 0.3)
            aim = eye + np.array([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch), np.sin(pitch)])
        rotations.append(look_at(eye, aim))
    return np.array(rotations)


def uniform(rng: np.random.Generator, n: int, lo, hi, look: str = "centre", target=None,
            planar: bool = False, blocked=None) -> PoseGraph:
    """`n` positions uniform in the box `[lo, hi]`, oriented toward `target` or at random.
    `blocked(points) -> bool mask` rejects positions (inside bodies); they are redrawn."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    positions = np.zeros((0, 3))
    for _ in range(100):
        draw = rng.uniform(lo, hi, size=(n, 3))
        if blocked is not None:
            draw = draw[~blocked(draw)]
        positions = np.concatenate([positions, draw])[:n]
        if len(positions) == n:
            break
    else:
        raise ValueError(f"could not place {n} poses outside the bodies in the region {lo} .. {hi}")
    target = (lo + hi) / 2 if target is None else target
    return PoseGraph(positions, _orient(positions, rng, look, target, planar), 0)


def grid(rng: np.random.Generator, counts, lo, hi, look: str = "centre", target=None,
         planar: bool = False) -> PoseGraph:
    """A regular grid of `counts` = (nx, ny, nz) positions spanning `[lo, hi]`."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    axes = [np.linspace(lo[i], hi[i], counts[i]) if counts[i] > 1 else np.array([(lo[i] + hi[i]) / 2])
            for i in range(3)]
    positions = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    target = (lo + hi) / 2 if target is None else target
    return PoseGraph(positions, _orient(positions, rng, look, target, planar), 0)
