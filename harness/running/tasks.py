"""The distributable units of work, as plain top-level functions of picklable arguments
(so any executor can ship them to a worker that has nothing but the installed package)."""

from __future__ import annotations

import traceback
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

from .. import registry
from ..spec.config import ResolvedDataset
from ..errors import HarnessError
from ..sensing.instance import Instance, build_instance
from .policies import make_policy
from .store import EpisodeRow
from ..sensing.posegraph import travelled
from .transport import instance_folder, model_file, pack, worker_root
from . import workers
from .workers import apply_thread_budget

_INSTANCES: "OrderedDict[str, Instance]" = OrderedDict()
_LRU_SIZE = 6


@dataclass(frozen=True)
class TaskFailure:
    """A unit whose plug-in code raised: reported under its name, the run goes on."""

    unit: str  # a reader's name of the unit (dataset, policy and world, or the world's key while rendering)
    error: str
    detail: str


def one_line(exc: BaseException, limit: int = 300) -> str:
    """An exception as one line of at most `limit` characters (a plug-in's message may be long)."""
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def cached_instance(dataset: ResolvedDataset, seed: int, key: str, where) -> Instance:
    """The instance from this worker's small LRU, else from the disk cache, else rendered.
    `where` is the cache folder or what stands for it on a worker that does not see it
    (`transport.instance_folder`)."""
    if key in _INSTANCES:
        _INSTANCES.move_to_end(key)
        return _INSTANCES[key]
    instance = build_instance(dataset, seed, instance_folder(where, key))  # from the disk cache, else rendered
    _INSTANCES[key] = instance
    while len(_INSTANCES) > _LRU_SIZE:
        _INSTANCES.popitem(last=False)
    return instance


def budgeted(fn, *args):
    """`fn(*args)` with this worker's kernel thread budget applied in the calling thread:
    how plug-in task functions (a learner's roll-ins) are shipped to workers."""
    apply_thread_budget()
    return fn(*args)


def render_task(unit_id: str, dataset: ResolvedDataset, seed: int, cache_dir: str | None):
    """Render one world's instance into the cache. Returns its key or a `TaskFailure`;
    with no `cache_dir` (a worker that does not see the client's), renders it into this
    worker's own folder and returns it packed, for the client to store."""
    try:
        apply_thread_budget()
        if cache_dir is None:
            folder = worker_root() / "instances"
            return pack(folder / build_instance(dataset, seed, folder).key)
        return build_instance(dataset, seed, Path(cache_dir)).key
    except HarnessError:
        raise  # a full disk or an unusable cache: the run stops with one line
    except Exception as exc:
        return TaskFailure(unit_id, one_line(exc), traceback.format_exc())


def episode_task(unit, dataset: ResolvedDataset, policy_spec, cache_dir, belief_spec=None,
                 model_path=None, containment=None):
    """Run one episode. Returns a store row (dict) or a `TaskFailure`. With a `containment`
    (`isolation: process` or `sandbox`), a non-clairvoyant policy is built and run in a
    policy process of its own. Clairvoyance is the registered class's, never an instance's.
    `cache_dir` and `model_path` are paths, or their `transport.Shipment` on a worker that
    does not see the client's folders."""
    from ..episode import run_episode
    from ..contracts.problem import Problem

    try:
        apply_thread_budget()
        instance = cached_instance(dataset, unit.world_seed, unit.instance_key, cache_dir)
        model_path = model_file(model_path)
        containment = here(containment)
        cls = registry.resolve("policy", policy_spec.id)
        clairvoyant = getattr(cls, "clairvoyant", False) is True
        if containment is not None and not clairvoyant:
            from .isolation import IsolatedPolicy, keeps_belief, sensor_geometry

            kept = getattr(cls, "reuses_process", False) is True and registry.code_hash("policy", policy_spec.id) is None
            policy = IsolatedPolicy(policy_spec, model_path, sensor_geometry(instance), belief_spec, containment,
                                    with_marks=keeps_belief(cls), kept=kept)
        else:
            policy = make_policy(policy_spec, model_path)
        problem = Problem(dataset.problem, instance.distances)
        factory = None
        if policy.needs_belief:
            from ..belief import belief_factory

            factory = belief_factory(belief_spec)
        try:
            result = run_episode(policy, instance, problem, unit.episode_seed, factory, clairvoyant=clairvoyant)
        finally:
            if containment is not None and not clairvoyant:
                policy.close()  # its process played this episode only
    except BaseException as exc:  # noqa: BLE001: a policy's SystemExit or KeyboardInterrupt is its unit's failure
        if isinstance(exc, KeyboardInterrupt) and workers.INTERRUPTED:  # the user's Ctrl-C, not a policy's
            raise
        where = f"{unit.dataset}/{unit.policy} on {unit.split} world {unit.world_index} (unit {unit.unit_id})"
        return TaskFailure(where, one_line(exc), traceback.format_exc())
    from ..sensing.reconstruction import reconstruction_steps

    steps = len(result.cumulative)
    chamfers, fscores = (padded(values, steps) for values in reconstruction_steps(instance, result.nodes))
    return EpisodeRow(
        unit_id=unit.unit_id, dataset=unit.dataset, split=unit.split, world_index=unit.world_index,
        world_seed=unit.world_seed, instance_key=unit.instance_key, policy=unit.policy,
        policy_spec=policy_spec.model_dump(mode="json"), problem=dataset.problem.model_dump(mode="json"),
        episode_seed=unit.episode_seed, nodes=result.nodes, rewards=result.rewards, cumulative=result.cumulative,
        final_reward=result.final_reward, travel=result.travel, steps=result.steps, wall_time=result.wall_time,
        replicate=unit.replicate, visible_share=visible_share(instance), chamfer=chamfers[-1], fscore=fscores[-1],
        travelled=travelled(instance.distances, result.nodes, steps), chamfer_steps=chamfers, fscore_steps=fscores,
    ).as_dict()


def here(containment):
    """`containment` on the machine that runs the episode: where bubblewrap cannot run (a
    cluster worker without it), plain processes (the manifest's per-worker record says so)."""
    from dataclasses import replace

    from ..containment.bwrap import bwrap_status

    if containment is not None and containment.sandbox and not bwrap_status()[0]:
        return replace(containment, sandbox=False)
    return containment


def padded(values: list, steps: int) -> list:
    """Per-step `values` of an episode's visited nodes, the last repeated to `steps` (an
    episode that ended early: its curves align with the others')."""
    return list(values) + [values[-1]] * (steps - len(values))


def visible_share(instance) -> float:
    """The share of a world's target surface voxels that some node of its pose graph sees:
    what a final reward of 1 covers of the whole surface (0 for a world without one)."""
    return instance.visible_count / instance.n_surface if instance.n_surface else 0.0
