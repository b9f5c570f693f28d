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


def policy_problems(policy_id: str, params: dict | None = None, seed: int = 0) -> list[str]:
    """Every broken rule of the policy contract: a Policy (or Learner) class with a strict
    Params; run on tiny 2D worlds (unconstrained and budgeted) it returns feasible integer
    nodes without being handed the world (unless clairvoyant), the same ones for the same
    episode seed. Learners are checked for their declaration only (training needs a suite)."""
    from .config import PoseGraphSpec, ProblemSpec
    from .episode import run_episode
    from .learner import Learner, is_learner
    from .policy import Policy
    from .problem import Problem

    try:
        cls = registry.resolve("policy", policy_id)
    except HarnessError as exc:
        return [str(exc)]
    if not (isinstance(cls, type) and issubclass(cls, (Policy, Learner))):
        return [f"{policy_id!r} resolves to {cls!r:.80}, not a Policy or Learner class"]
    problems = []
    model = getattr(cls, "Params", None)
    if model is not None and model.model_config.get("extra") != "forbid":
        problems.append("Params does not refuse unknown keys (a typo would be ignored): subclass harness.params.Params")
    if is_learner(cls):
        if not callable(getattr(cls, "fit", None)):
            problems.append("a learner needs fit(train, problem, oracle=None, belief_spec=None, progress=None)")
        return problems
    from .belief import belief_factory

    dataset = resolve_dataset(DatasetSpec(name="check", world="parallel_lines", dimension=2, test=1,
                                          pose_graph=PoseGraphSpec(kind="uniform", n=16, look="random",
                                                                   lo=(-4.0, -4.0, 0.5), hi=(4.0, 4.0, 0.5))), None)
    instance = build_instance(dataset, seed)
    for spec in (ProblemSpec(kind="hidden_unc", T=4), ProblemSpec(kind="hidden_con", T=4, budget=8.0)):
        try:
            runs = []
            for _ in range(2):
                policy = cls(**(params or {}))
                factory = belief_factory(None) if policy.needs_belief else None
                runs.append(run_episode(policy, instance, Problem(spec, instance.distances), seed, factory).nodes)
        except Exception as exc:
            problems.append(f"{spec.kind}: an episode fails: {type(exc).__name__}: {str(exc)[:200]}")
            continue
        if runs[0] != runs[1]:
            problems.append(f"{spec.kind}: the same episode seed gave different nodes {runs[0]} and {runs[1]} "
                            "(use only the rng that reset gives)")
    return problems


def check_policy(policy_id: str, params: dict | None = None, seed: int = 0) -> None:
    """Check the policy contract (see `policy_problems`); raises `ContractError` listing
    every broken rule."""
    problems = policy_problems(policy_id, params, seed)
    if problems:
        raise ContractError(f"policy {policy_id!r}", problems)
