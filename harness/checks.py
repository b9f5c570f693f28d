"""Contract checks that ship with the harness (public API), as Gymnasium ships `check_env`:
run a plug-in through its contract and report what it breaks."""

from __future__ import annotations

import numpy as np

from .config import DatasetSpec
from .sensing.instance import build_instance
from .suite import resolve_dataset

COVERAGE_FLOOR = 0.5  # share of the target surface the default pose graph must see


def check_world(world_id: str, seed: int = 0, dimension: int = 3, other_seed: int = 1) -> dict:
    """Check the world contract for `world_id`: deterministic scene and instance per seed,
    non-empty targets, and a default pose graph that sees at least `COVERAGE_FLOOR` of the
    target surface voxels. Returns the measured figures; raises AssertionError on failure."""
    dataset = resolve_dataset(DatasetSpec(name="check", world=world_id, dimension=dimension, test=1), None)
    first = build_instance(dataset, seed)
    second = build_instance(dataset, seed)
    other = build_instance(dataset, other_seed)
    if first.scene_fingerprint != second.scene_fingerprint:
        raise AssertionError(f"{world_id}: same seed gave different scenes")
    if not (np.array_equal(first.covered, second.covered) and np.array_equal(first.ranges, second.ranges)):
        raise AssertionError(f"{world_id}: same seed gave different instances")
    if first.scene_fingerprint == other.scene_fingerprint:
        raise AssertionError(f"{world_id}: different seeds gave the same scene")
    if first.n_surface == 0:
        raise AssertionError(f"{world_id}: no target surface voxels")
    share = first.visible_count / first.n_surface
    if share < COVERAGE_FLOOR:
        raise AssertionError(f"{world_id}: default pose graph sees {share:.2f} of the target surface "
                             f"(floor {COVERAGE_FLOOR})")
    return {"world": world_id, "dimension": dimension, "surface_voxels": first.n_surface,
            "visible_share": share, "target_hit_in_surface": first.target_hit_in_surface,
            "fingerprint": first.scene_fingerprint}
