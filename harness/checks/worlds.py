"""The world contract, rule by rule: a `WorldGenerator` with a strict `Params`, a scene of
the asked dimension, deterministic per seed, different across seeds, with targets, and a
default pose graph that sees at least `COVERAGE_FLOOR` of them."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .. import registry
from ..contracts.scene import DegenerateWorld, check_scene
from ..contracts.world import WorldGenerator
from ..errors import HarnessError
from ..sensing.instance import build_instance, make_scene
from ..spec.config import DatasetSpec
from ..spec.suite import LOOSE_PARAMS, is_loose, resolve_dataset
from .rules import Broken, ContractError, Rule, problems_of

COVERAGE_FLOOR = 0.5  # share of the target surface the default pose graph must see


class _World:
    """What the world rules measure, each part built once."""

    def __init__(self, world_id, dimension, seed, other_seed, params):
        self.id, self.dimension, self.seed, self.other_seed, self.params = world_id, dimension, seed, other_seed, params
        self.figures = {"world": world_id, "dimension": dimension}

    @cached_property
    def world(self):
        try:
            world = registry.resolve("world", self.id)
        except HarnessError as exc:
            raise Broken(str(exc)) from None
        if not isinstance(world, WorldGenerator):
            raise Broken(f"{self.id!r} resolves to {type(world).__name__}, not a harness.WorldGenerator")
        return world

    @cached_property
    def dataset(self):
        if self.dimension not in self.world.dimensions:
            raise Broken(f"declares no default pose graph and voxel size for {self.dimension}D")
        return resolve_dataset(DatasetSpec(name="check", world=self.id, dimension=self.dimension, test=1,
                                           params=dict(self.params or {})), None)

    @cached_property
    def instances(self):
        """The instances of the seed (twice) and of the other seed."""
        try:
            return tuple(build_instance(self.dataset, s, checked=False) for s in (self.seed, self.seed,
                                                                                   self.other_seed))
        except Broken:
            raise
        except Exception as exc:  # the plug-in's own failure is one of the findings
            raise Broken(f"building a {self.dimension}D instance fails: {type(exc).__name__}: {exc}") from None


def world_checks(world_id: str, dimension: int = 3, seed: int = 0, other_seed: int = 1,
                 params: dict | None = None, context: _World | None = None) -> list[Rule]:
    """The world contract's rules for `world_id` in `dimension`; `params` are the world's
    (a world with a required parameter, such as a file, needs them)."""
    w = context or _World(world_id, dimension, seed, other_seed, params)

    def strict_params():
        return [LOOSE_PARAMS] if is_loose(w.world.Params) else []

    def scene_is_sound():
        first = w.instances[0]
        if w.world.record is None:
            try:
                check_scene(make_scene(w.dataset, w.seed, checked=False), "its scene")
            except DegenerateWorld as exc:
                return [str(exc)]
        return [] if first is not None else ["no instance"]

    def deterministic():
        first, second, _ = w.instances
        if first.scene_fingerprint != second.scene_fingerprint:
            return ["the same seed gave different scenes (generate must use only the rng it is given)"]
        if not (np.array_equal(first.covered, second.covered) and np.array_equal(first.ranges, second.ranges)):
            return ["the same seed gave different instances"]
        return []

    def seeds_differ():
        first, _, other = w.instances
        if w.world.record is not None:  # one recording: a seed draws which of its frames are the nodes
            same = np.array_equal(first.positions, other.positions)
            return ["different seeds gave the same pose graph (a seed draws the frames)"] if same else []
        return ["different seeds gave the same scene"] if first.scene_fingerprint == other.scene_fingerprint else []

    def has_targets():
        first = w.instances[0]
        return [] if first.n_surface else ["the scene has no target surface voxels (mark the bodies worth seeing "
                                           "role='target')"]

    def sees_targets():
        first = w.instances[0]
        if not first.n_surface:
            return []
        share = first.visible_count / first.n_surface
        w.figures.update(surface_voxels=first.n_surface, visible_share=share,
                         target_hit_in_surface=first.target_hit_in_surface, fingerprint=first.scene_fingerprint)
        return [] if share >= COVERAGE_FLOOR else [f"the default pose graph sees {share:.2f} of the target surface "
                                                   f"(floor {COVERAGE_FLOOR})"]

    return [Rule("is a WorldGenerator", lambda: [] if w.world else []), Rule("has a strict Params", strict_params),
            Rule(f"supports {dimension}D", lambda: [] if w.dataset else []),
            Rule("builds a sound scene", scene_is_sound), Rule("is deterministic per seed", deterministic),
            Rule("differs across seeds", seeds_differ), Rule("has targets", has_targets),
            Rule("its pose graph sees its targets", sees_targets)]


def world_problems(world_id: str, dimension: int = 3, seed: int = 0, other_seed: int = 1,
                   params: dict | None = None) -> tuple[list, dict]:
    """(every broken rule of the world contract, the measured figures)."""
    context = _World(world_id, dimension, seed, other_seed, params)
    problems = problems_of(world_checks(world_id, dimension, seed, other_seed, params, context))
    return problems, context.figures


def check_world(world_id: str, seed: int = 0, dimension: int = 3, other_seed: int = 1,
                params: dict | None = None) -> dict:
    """Check the world contract for `world_id` (`world_checks`). Returns the measured
    figures; raises `ContractError` listing every broken rule."""
    problems, figures = world_problems(world_id, dimension, seed, other_seed, params)
    if problems:
        raise ContractError(f"world {world_id!r} ({dimension}D)", problems)
    return figures
