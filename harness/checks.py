"""Contract checks that ship with the harness (public API), as Gymnasium ships `check_env`:
run a plug-in through its contract and report every rule it breaks, in one list."""

from __future__ import annotations

import numpy as np

from . import registry
from .spec.config import DatasetSpec
from .errors import HarnessError
from .contracts.scene import DegenerateWorld, check_scene
from .sensing.instance import build_instance, make_scene
from .spec.suite import LOOSE_PARAMS, is_loose, resolve_dataset
from .contracts.world import WorldGenerator

COVERAGE_FLOOR = 0.5  # share of the target surface the default pose graph must see


class ContractError(AssertionError):
    """A plug-in breaks its contract; `problems` lists every broken rule."""

    def __init__(self, subject: str, problems: list[str]):
        self.problems = list(problems)
        super().__init__(f"{subject} breaks {len(problems)} rule(s):\n" + "\n".join(f"  - {p}" for p in problems))


def world_problems(world_id: str, dimension: int = 3, seed: int = 0, other_seed: int = 1,
                   params: dict | None = None) -> tuple[list, dict]:
    """(every broken rule of the world contract, the measured figures); `params` are the
    world's (a world with a required parameter, such as a file, needs them)."""
    problems, figures = [], {"world": world_id, "dimension": dimension}
    try:
        world = registry.resolve("world", world_id)
    except HarnessError as exc:
        return [str(exc)], figures
    if not isinstance(world, WorldGenerator):
        return [f"{world_id!r} resolves to {type(world).__name__}, not a harness.contracts.world.WorldGenerator"], figures
    if is_loose(world.Params):
        problems.append(LOOSE_PARAMS)
    if dimension not in world.dimensions:
        return problems + [f"declares no default pose graph and voxel size for {dimension}D"], figures
    try:
        dataset = resolve_dataset(DatasetSpec(name="check", world=world_id, dimension=dimension, test=1,
                                              params=dict(params or {})), None)
        first, second, other = (build_instance(dataset, s, checked=False) for s in (seed, seed, other_seed))
        try:
            if world.record is None:
                check_scene(make_scene(dataset, seed, checked=False), "its scene")
        except DegenerateWorld as exc:
            problems.append(str(exc))
    except Exception as exc:  # the plug-in's own failure is one of the findings
        return problems + [f"building a {dimension}D instance fails: {type(exc).__name__}: {exc}"], figures
    if first.scene_fingerprint != second.scene_fingerprint:
        problems.append("the same seed gave different scenes (generate must use only the rng it is given)")
    elif not (np.array_equal(first.covered, second.covered) and np.array_equal(first.ranges, second.ranges)):
        problems.append("the same seed gave different instances")
    if world.record is not None:  # one recording: a seed draws which of its frames are the nodes
        if np.array_equal(first.positions, other.positions):
            problems.append("different seeds gave the same pose graph (a seed draws the frames)")
    elif first.scene_fingerprint == other.scene_fingerprint:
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


def check_world(world_id: str, seed: int = 0, dimension: int = 3, other_seed: int = 1,
                params: dict | None = None) -> dict:
    """Check the world contract for `world_id`: a WorldGenerator with a strict Params, a
    scene of the asked dimension, deterministic per seed, different across seeds, with
    targets, a default pose graph that sees at least `COVERAGE_FLOOR` of them. Returns the
    measured figures; raises `ContractError` listing every broken rule."""
    problems, figures = world_problems(world_id, dimension, seed, other_seed, params)
    if problems:
        raise ContractError(f"world {world_id!r} ({dimension}D)", problems)
    return figures


def _tiny_dataset():
    """16 uniform nodes on a 2D parallel-lines world: fast enough to run a contract on."""
    from .spec.config import PoseGraphSpec

    return resolve_dataset(DatasetSpec(name="check", world="parallel_lines", dimension=2, test=1,
                                       pose_graph=PoseGraphSpec(kind="uniform", n=16, look="random",
                                                                lo=(-4.0, -4.0, 0.5), hi=(4.0, 4.0, 0.5))), None)


def policy_problems(policy_id: str, params: dict | None = None, seed: int = 0) -> list[str]:
    """Every broken rule of the policy contract: a Policy (or Learner) class with a strict
    Params; run on tiny 2D worlds (unconstrained and budgeted) it returns feasible integer
    nodes without being handed the world (unless clairvoyant), the same ones for the same
    episode seed. A learner is checked by `learner_problems`."""
    from .spec.config import ProblemSpec
    from .episode import run_episode
    from .contracts.learner import Learner, is_learner
    from .contracts.policy import Policy
    from .contracts.problem import Problem

    try:
        cls = registry.resolve("policy", policy_id)
    except HarnessError as exc:
        return [str(exc)]
    if not (isinstance(cls, type) and issubclass(cls, (Policy, Learner))):
        return [f"{policy_id!r} resolves to {cls!r:.80}, not a Policy or Learner class"]
    problems = []
    model = getattr(cls, "Params", None)
    if is_loose(model):
        problems.append(LOOSE_PARAMS)
    if is_learner(cls):
        return problems + learner_problems(policy_id, params, seed)
    from .belief import belief_factory

    instance = build_instance(_tiny_dataset(), seed)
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


QUICK = {"iterations": 2, "rollins": 4}  # learner parameters the check shrinks, when the learner has them


def learner_problems(policy_id: str, params: dict | None = None, seed: int = 0, train_worlds: int = 3) -> list[str]:
    """Every broken rule of the learner contract (`harness.contracts.learner`): `__init__` takes the
    parameters and `random_state` and fits nothing; `fit(train, problem, oracle=None,
    belief_spec=None, progress=None)` on a small 2D train split returns `self` with a
    non-clairvoyant `policy_` that pickles (the harness stores it), a JSON-serialisable
    `history_` of dicts with a `validation` score (per iteration, or at the end) and a
    `best_iteration_` that is None or points into it; the same
    `random_state` gives the same history and the same choices on a world it never saw;
    `TrainSplit` refuses it a test world. `iterations` and `rollins`, when the learner
    has them, are shrunk (`QUICK`) unless given."""
    import inspect
    import json
    import pickle

    from .spec.config import ProblemSpec
    from .episode import run_episode
    from .errors import FairnessError
    from .contracts.learner import TrainSplit, is_learner
    from .contracts.policy import Policy
    from .contracts.problem import Problem

    try:
        cls = registry.resolve("policy", policy_id)
    except HarnessError as exc:
        return [str(exc)]
    if not (isinstance(cls, type) and is_learner(cls)):
        return [f"{policy_id!r} is not a learner class (is_learner = True, a harness.contracts.learner.Learner)"]
    problems = []
    fit = getattr(cls, "fit", None)
    names = list(inspect.signature(fit).parameters) if callable(fit) else []
    if names[1:3] != ["train", "problem"] or not {"oracle", "belief_spec", "progress"} <= set(names):
        return problems + [f"fit must be fit(self, train, problem, oracle=None, belief_spec=None, progress=None) "
                           f"(got {names})"]
    fields = getattr(getattr(cls, "Params", None), "model_fields", {})
    given = {**{k: v for k, v in QUICK.items() if k in fields}, **(params or {})}
    dataset = _tiny_dataset()
    instances = [build_instance(dataset, seed + 10 + i) for i in range(train_worlds)]
    unseen = build_instance(dataset, seed)
    spec = ProblemSpec(kind="hidden_unc", T=4)
    try:
        TrainSplit((instances[0], unseen), frozenset({unseen.key}))
        problems.append("TrainSplit accepted a test world (the harness's own guard is broken)")
    except FairnessError:
        pass

    def fitted():
        learner = cls(**given, random_state=seed)
        if any(k.endswith("_") and not k.startswith("_") for k in vars(learner)):
            problems.append("__init__ sets fitted attributes (names ending in '_'): fit does the work")
        out = learner.fit(TrainSplit(tuple(instances), frozenset({unseen.key}), dataset=dataset), spec,
                          progress=lambda m: None)
        if out is not learner:
            problems.append("fit does not return self")
        return learner

    try:
        first, second = fitted(), fitted()
    except Exception as exc:
        return problems + [f"fit fails: {type(exc).__name__}: {str(exc)[:200]}"]
    policy = getattr(first, "policy_", None)
    history = getattr(first, "history_", None)
    if not isinstance(policy, Policy):
        return problems + [f"policy_ is {type(policy).__name__}, not a harness.contracts.policy.Policy"]
    if policy.clairvoyant:
        problems.append("policy_ is clairvoyant: a learned policy must act on the observation alone")
    if not (isinstance(history, list) and all(isinstance(h, dict) for h in history)
            and any("validation" in h for h in history)):
        problems.append("history_ must be a list of dicts, with a 'validation' score in at least one")
    else:
        try:
            json.dumps(history, default=float)
        except (TypeError, ValueError) as exc:
            problems.append(f"history_ is not JSON-serialisable: {exc}")
        best = getattr(first, "best_iteration_", "missing")
        if best == "missing" or not (best is None or (isinstance(best, int) and 1 <= best <= len(history))):
            problems.append(f"best_iteration_ must be None or 1..{len(history)} (got {best!r})")
        if [h.get("validation") for h in history] != [h.get("validation") for h in (second.history_ or [])]:
            problems.append("the same random_state gave different validation scores")
    try:
        pickle.dumps(policy)
    except Exception as exc:
        problems.append(f"policy_ does not pickle (the harness stores it): {type(exc).__name__}: {exc}")
    try:
        runs = [run_episode(learner.policy_, unseen, Problem(spec, unseen.distances), seed,
                            _belief(learner.policy_)).nodes for learner in (first, second)]
        if runs[0] != runs[1]:
            problems.append(f"the same random_state gave different choices {runs[0]} and {runs[1]}")
    except Exception as exc:
        problems.append(f"policy_ fails on an unseen world: {type(exc).__name__}: {str(exc)[:200]}")
    return problems


def _belief(policy):
    from .belief import belief_factory

    return belief_factory(None) if policy.needs_belief else None


def check_learner(policy_id: str, params: dict | None = None, seed: int = 0) -> None:
    """Check the learner contract (see `learner_problems`); raises `ContractError` listing
    every broken rule."""
    problems = learner_problems(policy_id, params, seed)
    if problems:
        raise ContractError(f"learner {policy_id!r}", problems)
