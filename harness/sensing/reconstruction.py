"""Reconstruction quality, as learned next-best-view work reports it: the Chamfer distance
and the F-score between the points an episode observed and the true target surface.

- Observed points: the world points of every target hit of the measurements an episode
  made (the sensing is exact, so each lies on a target's surface), one kept per cell of a
  quarter voxel (many views see the same spot).
- The true surface: the centres of the target's surface voxels, the set coverage counts.
- Chamfer distance (metres): the mean distance from an observed point to the nearest
  surface centre, plus the mean distance from a surface centre to the nearest observed
  point. With exact sensing the first term is the voxels' discretisation (at most half a
  voxel's diagonal); the second is what is still missing, and how far it is from what was
  seen.
- F-score at a threshold (one voxel by default): precision, the share of observed points
  within it of the surface; recall, the share of surface centres within it of an observed
  point; their harmonic mean (0 where nothing was observed)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .instance import HIT_TARGET, Instance


def observed_points(instance: Instance, nodes) -> np.ndarray:
    """(m, 3) world points of the target hits measured at `nodes`, the first of each cell of
    a quarter voxel."""
    parts = []
    for node in dict.fromkeys(int(n) for n in nodes):
        rays = np.asarray(instance.hit_kind[node]) == HIT_TARGET
        directions = np.asarray(instance.directions)[rays] @ np.asarray(instance.rotations[node]).T
        parts.append(np.asarray(instance.positions[node]) + directions * np.asarray(instance.ranges[node])[rays, None])
    points = np.concatenate(parts) if parts else np.zeros((0, 3))
    if not len(points):
        return points
    cells = np.floor(points / (instance.grid.voxel_size / 4)).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]  # one integer per cell
    _, first = np.unique(keys, return_index=True)
    return points[np.sort(first)]


def surface_points(instance: Instance) -> np.ndarray:
    """(S, 3) the centres of the target's surface voxels."""
    return instance.grid.centres(np.asarray(instance.surface, np.int64))


def chamfer_and_fscore(observed: np.ndarray, surface: np.ndarray, threshold: float) -> tuple[float, float]:
    """(Chamfer distance, F-score at `threshold`) between two point sets (see the module
    text); (inf, 0) where either is empty."""
    if not len(observed) or not len(surface):
        return float("inf"), 0.0
    to_surface, _ = cKDTree(surface).query(observed)
    to_observed, _ = cKDTree(observed).query(surface)
    precision = float(np.mean(to_surface <= threshold))
    recall = float(np.mean(to_observed <= threshold))
    fscore = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return float(to_surface.mean() + to_observed.mean()), fscore


def reconstruction(instance: Instance, nodes, threshold: float | None = None) -> tuple[float, float]:
    """(Chamfer distance in metres, F-score) of an episode that measured at `nodes`; the
    threshold defaults to the grid's voxel size."""
    threshold = instance.grid.voxel_size if threshold is None else threshold
    return chamfer_and_fscore(observed_points(instance, nodes), surface_points(instance), threshold)


def reconstruction_steps(instance: Instance, nodes, threshold: float | None = None) -> tuple[list, list]:
    """([Chamfer distance], [F-score]) after each step of an episode that measured at
    `nodes` (step t has measured at nodes[:t + 1]); the last pair is `reconstruction`'s.
    Incremental: each step's new points are kept where their quarter-voxel cell is new,
    their distances to the surface computed once, and each surface centre's distance to
    the nearest observed point lowered by the new points alone."""
    threshold = instance.grid.voxel_size if threshold is None else threshold
    surface = surface_points(instance)
    surface_tree = cKDTree(surface) if len(surface) else None
    seen = [np.zeros(0, np.int64)]  # the keys of the cells kept so far (a list: updated in place)
    to_surface_parts: list = []
    to_observed = np.full(len(surface), np.inf)
    chamfers, fscores, measured = [], [], set()
    for node in (int(n) for n in nodes):
        if node not in measured:
            measured.add(node)
            new = _new_points(instance, node, seen)
            if len(new) and surface_tree is not None:
                to_surface_parts.append(surface_tree.query(new)[0])
                to_observed = np.minimum(to_observed, cKDTree(new).query(surface)[0])
        if not to_surface_parts or surface_tree is None:
            chamfers.append(float("inf"))
            fscores.append(0.0)
            continue
        to_surface = np.concatenate(to_surface_parts)
        precision, recall = float(np.mean(to_surface <= threshold)), float(np.mean(to_observed <= threshold))
        fscores.append(2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0)
        chamfers.append(float(to_surface.mean() + to_observed.mean()))
    return chamfers, fscores


def _new_points(instance: Instance, node: int, seen: list) -> np.ndarray:
    """The target hits measured at `node` whose quarter-voxel cell is not among `seen` (the
    first of each cell, in ray order); their cells' keys are appended to `seen`."""
    rays = np.asarray(instance.hit_kind[node]) == HIT_TARGET
    directions = np.asarray(instance.directions)[rays] @ np.asarray(instance.rotations[node]).T
    points = np.asarray(instance.positions[node]) + directions * np.asarray(instance.ranges[node])[rays, None]
    cells = np.floor(points / (instance.grid.voxel_size / 4)).astype(np.int64) + _OFFSET
    keys = (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]  # one integer per cell (|cell| < 2**20)
    unique, first = np.unique(keys, return_index=True)
    fresh = ~np.isin(unique, seen[0], assume_unique=True) if len(seen[0]) else np.ones(len(unique), bool)
    seen[0] = np.union1d(seen[0], unique[fresh])
    return points[np.sort(first[fresh])]


_OFFSET = 1 << 20
