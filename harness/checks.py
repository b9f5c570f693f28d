"""Contract checks that ship with the harness (public API), as Gymnasium ships `check_env`:
run a plug-in through its contract and report every rule it breaks, in one list."""

from __future__ import annotations

import numpy as np

from . import registry
from .config import DatasetSpec
from .errors import HarnessError
from .sensing.instance import build_instance
from .suite import resolve_dataset
from .world import WorldGenerator

COVERAGE_FLOOR = 0.5  # share of the target surface the default pose graph must see


class ContractError(AssertionError):
    """A plug-in breaks its contract; `problems` lists every broken rule."""

    def __init__(self, subject: str, problems: list[str]):
        self.problems = list(problems)
        super().__init__(f"{subject} breaks {len(problems)} rule(s):\n" + "\n".join(f"  - {p}" for p in problems))


def world_problems(world_id: str, dimension: int = 3, seed: int = 0, other_seed: int = 1) -> tuple[list, dict]:
    """(every broken rule of the world contract, the measured figures)."""
    problems, figures = [], {"world": world_id, "dimension": dimension}
    try:
        world = registry.resolve("world", world_id)
    except HarnessError as exc:
        return [str(exc)], figures
    if not isinstance(world, WorldGenerator):
        return [f"{world_id!r} resolves to {type(world).__name__}, not a harness.world.WorldGenerator"], figures
    if world.Params.model_config.get("extra") != "forbid":
        problems.append("Params does not refuse unknown keys (a typo would be ignored): subclass harness.params.Params")
    if dimension not in world.dimensions:
        return problems + [f"declares no default pose graph and voxel size for {dimension}D"], figures
    try:
        dataset = resolve_dataset(DatasetSpec(name="check", world=world_id, dimension=dimension, test=1), None)
        first, second, other = (build_instance(dataset, s) for s in (seed, seed, other_seed))
    except Exception as exc:  # the plug-in's own failure is one of the findings
        return problems + [f"building a {dimension}D instance fails: {type(exc).__name__}: {exc}"], figures
    if first.scene_fingerprint != second.scene_fingerprint:
        problems.append("the same seed gave different scenes (generate must use only the rng it is given)")
    elif not (np.array_equal(first.covered, second.covered) and np.array_equal(first.ranges, second.ranges)):
        problems.append("the same seed gave different instances")
    if first.scene_fingerprint == other.scene_fingerprint:
        problems.append("different seeds gave the same scene")
    if first.n_surface == 0:
        problems.append("the scene has no target surface voxels (mark the bodies worth seeing role='target')")
    else:
        share = first.visible_count / first.n_surface
        figures.update(surface_voxels=first.n_surface, visible_share=share,
                       target_hit_in_surface=first.target_hit_in_surface, fingerprint=first.scene_fingerprint)
        if share < COVERAGE_FLOOR:
            problems.append(f"the default pose graph sees {share:.2f} of the target surface (floor {COVERAGE_FLOOR})")
    return problems, figures


def check_world(world_id: str, seed: int = 0, dimension: int = 3, other_seed: int = 1) -> dict:
    """Check the world contract for `world_id`: a WorldGenerator with a strict Params, a
    scene of the asked dimension, deterministic per seed, different across seeds, with
    targets, a default pose graph that sees at least `COVERAGE_FLOOR` of them. Returns the
    measured figures; raises `ContractError` listing every broken rule."""
    problems, figures = world_problems(world_id, dimension, seed, other_seed)
    if problems:
        raise ContractError(f"world {world_id!r} ({dimension}D)", problems)
    return figures
