"""String ids mapped to lazy ``"module:attr"`` entry points, for worlds, policies,
sensors and information-gain metrics (a metric is also a heuristic policy id). Built-ins are declared here as strings; nothing in `harness` imports the
plug-in packages except through `resolve`."""

from __future__ import annotations

import functools
import importlib
import os
import sys
from dataclasses import dataclass

from .errors import PluginError, UnknownId

KINDS = ("world", "policy", "sensor", "metric", "executor")
METRIC_HEURISTICS = "heuristics.information_gain"  # builds the heuristic of a registered metric


@dataclass(frozen=True)
class Entry:
    kind: str
    id: str
    entry_point: str  # "module:attr"
    description: str


_REGISTRY: dict[str, dict[str, Entry]] = {kind: {} for kind in KINDS}


def register(kind: str, id: str, entry_point: str, description: str = "") -> None:
    """Register `id` of `kind` as the lazy entry point ``"module:attr"``."""
    if kind not in _REGISTRY:
        raise ValueError(f"unknown registry kind {kind!r}")
    if ":" not in entry_point:
        raise ValueError(f"entry point must be 'module:attr', got {entry_point!r}")
    _REGISTRY[kind][id] = Entry(kind, id, entry_point, description)
    if kind == "metric" and id not in _REGISTRY["policy"]:
        register("policy", id, f"{METRIC_HEURISTICS}:{id}", f"IG: {description}" if description else "IG heuristic")


def entries(kind: str) -> list[Entry]:
    """The registrations of `kind` (world, sensor, policy, metric, executor), by id."""
    return sorted(_REGISTRY[kind].values(), key=lambda e: e.id)


def ids(kind: str) -> list[str]:
    """The ids registered as `kind` (`harness.registered("policy")`), sorted."""
    return sorted(_REGISTRY[kind])


def is_known(kind: str, id: str) -> bool:
    """Whether `id` is registered as `kind` or is a ``"module:attr"`` entry point."""
    return id in _REGISTRY[kind] or ":" in id


def check_known(kind: str, id: str, where: str | None = None) -> None:
    """Raise `UnknownId` (with suggestions) unless `id` is registered or a 'module:attr'."""
    if not is_known(kind, id):
        raise UnknownId(kind, id, ids(kind), where)


def load_entry_point(entry_point: str, where: str | None = None):
    """The object a ``"module:attr"`` string names (its module imported).

    Args:
        entry_point: ``"module:attr"`` (attr may be dotted).
        where: the suite key it came from, for the error message.

    Raises:
        PluginError: one line naming it, when the module or the attribute cannot be had.
    """
    module_name, _, attr = entry_point.partition(":")
    prefix = f"{where}: " if where else ""
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise PluginError(f"{prefix}cannot import module {module_name!r}: {exc}") from None
    except Exception as exc:  # a plug-in that fails on import
        raise PluginError(f"{prefix}module {module_name!r} fails on import: {type(exc).__name__}: {exc}") from None
    try:
        return getattr(module, attr)
    except AttributeError:
        raise PluginError(f"{prefix}module {module_name!r} has no attribute {attr!r}") from None


def resolve(kind: str, id: str, where: str | None = None):
    """The object registered as `id` (or named by a ``"module:attr"`` id)."""
    if kind == "policy" and id in _REMOTE:
        return _REMOTE[id]
    entry = _REGISTRY[kind].get(id)
    if entry is not None:
        return load_entry_point(entry.entry_point, where)
    if ":" in id:
        return load_entry_point(id, where)
    raise UnknownId(kind, id, ids(kind), where)


PLUGIN_PATH_VAR = "INFOGATHER_PLUGIN_PATH"  # folders searched for plug-ins, inherited by workers


def add_plugin_dirs(folders) -> None:
    """Search `folders` for plug-in modules, in this process and (through the
    environment) in every worker and policy process it starts."""
    known = [f for f in os.environ.get(PLUGIN_PATH_VAR, "").split(os.pathsep) if f]
    merged = list(dict.fromkeys([*map(str, folders), *known]))
    os.environ[PLUGIN_PATH_VAR] = os.pathsep.join(merged)
    _use_plugin_dirs()


def plugin_dirs() -> list[str]:
    """The folders searched for plug-in modules (see `add_plugin_dirs`)."""
    return [f for f in os.environ.get(PLUGIN_PATH_VAR, "").split(os.pathsep) if f]


def _use_plugin_dirs() -> None:
    for folder in [f for f in os.environ.get(PLUGIN_PATH_VAR, "").split(os.pathsep) if f]:
        if folder not in sys.path:
            sys.path.append(folder)  # after the standard library and the installed packages


def import_plugins(modules, where: str = "plugins", first: int = 0) -> None:
    """Import third-party plug-in modules here; they call `register` on import. The folders
    of `add_plugin_dirs` (the suite file's folder) are searched after the standard library
    and the installed packages (a plug-in cannot shadow them). Under isolation the harness
    imports them through `harness.containment.plugin_probe.load_plugins` instead."""
    modules = list(modules)
    check_plugin_names(modules, where, first)
    _use_plugin_dirs()
    for index, name in enumerate(modules, first):
        _import_one(name, f"{where}[{index}]")


def check_plugin_names(modules, where: str = "plugins", first: int = 0) -> None:
    """Refuse a plug-in module named as a standard library module (it could not be imported
    without shadowing that module, or would silently be that module)."""
    for index, name in enumerate(modules, first):
        if name.split(".")[0] in sys.stdlib_module_names:
            raise PluginError(f"{where}[{index}]: module {name!r} has the name of a standard library module "
                              "(rename the plug-in)")


def _import_one(name: str, where: str) -> None:
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as exc:
        raise PluginError(f"{where}: cannot import module {name!r}: {exc}") from None
    except Exception as exc:
        raise PluginError(f"{where}: module {name!r} fails on import: {type(exc).__name__}: {exc}") from None


_REMOTE: dict[str, type] = {}  # policy id -> its stand-in here (`register_remote`)


def register_remote(entry: dict, probe) -> None:
    """Register a policy whose module runs only in its own process (`harness.containment.plugin_probe`):
    here it is a stand-in class with the flags `entry` describes; making one is refused."""
    from .errors import FairnessError
    from .contracts.policy import Policy

    def refuse(self, **params):
        raise FairnessError(f"policy {entry['id']!r} runs only in its own process (its module is not imported by "
                            "the harness)")

    _REMOTE[entry["id"]] = type(f"Remote[{entry['id']}]", (Policy,), {
        "clairvoyant": False, "needs_belief": entry["needs_belief"], "is_learner": bool(entry.get("learner")),
        "remote": probe, "__init__": refuse})
    _REGISTRY["policy"][entry["id"]] = Entry("policy", entry["id"], entry["entry_point"], entry["description"])


def entry(kind: str, id: str) -> Entry:
    return _REGISTRY[kind][id]


# Built-ins (strings only: importing them is deferred to `resolve`).
_BUILTINS = [
    ("world", "office_desk", "worlds.office_desk:WORLD", "a desk with 3-10 random objects on it (targets)"),
    ("world", "forest", "worlds.forest:WORLD", "Poisson forest of cylindrical trunks with optional crowns"),
    ("world", "blocks", "worlds.blocks:WORLD", "rectangular blocks distributed around the map's periphery"),
    ("world", "parallel_lines", "worlds.parallel_lines:WORLD", "two parallel thin walls under a random affine transform"),
    ("world", "desk_objects", "worlds.desk_objects:WORLD", "the office desk with real meshes (pybullet_data) as objects"),
    ("world", "mesh_file", "worlds.mesh_file:WORLD", "a mesh file (or one per seed from a folder) on a ground plane"),
    ("world", "monastery", "worlds.monastery:WORLD", "a region of pybullet_data's samurai monastery (125k triangles)"),
    ("world", "tum_rgbd", "worlds.tum_rgbd:WORLD", "a recorded TUM RGB-D sequence: its depth frames are the measurements"),
    ("executor", "local", "harness.running.executors:LocalExecutor", "a process pool on this machine (workers forked from a fork server)"),
    ("executor", "dask", "harness.running.dask_executor:DaskExecutor",
     "a Dask cluster: a scheduler's address, or a local cluster (the [dask] extra)"),
    ("sensor", "depth_camera", "harness.sensing.sensors:DepthCamera", "pinhole depth camera, PyBullet TinyRenderer (3D)"),
    ("sensor", "planar_laser", "harness.sensing.sensors:PlanarLaser", "planar laser scanner via rayTestBatch (2D)"),
    ("policy", "random", "heuristics.random_policy:RandomPolicy", "uniformly random feasible node (seeded)"),
    ("policy", "oracle_greedy", "oracles.greedy:GreedyOracle", "clairvoyant: best one-step coverage gain"),
    ("policy", "oracle_gcb", "oracles.gcb:GCBOracle", "clairvoyant: replanning generalized cost-benefit (budgeted)"),
    ("policy", "oracle_hallucinating", "oracles.hallucinating:HallucinatingOracle",
     "belief-only reference: best posterior-expected oracle value over a bank of train-split worlds"),
    ("policy", "reward_ft", "learners.forward_training:RewardFT", "learned: ForwardTraining on one-step reward"),
    ("policy", "qval_ft", "learners.forward_training:QvalFT", "learned: ForwardTraining on GCB reward-to-go"),
    ("policy", "reward_agg", "learners.aggrevate:RewardAgg", "learned: DAgger on clairvoyant one-step reward"),
    ("policy", "qval_agg", "learners.aggrevate:QvalAgg", "learned: AggreVaTe on GCB reward-to-go"),
    ("policy", "gym_policy", "learners.gym_policy:GymPolicy", "an agent obs -> action from the Gymnasium environment"),
    ("policy", "lawnmower", "heuristics.lawnmower:Lawnmower", "non-adaptive boustrophedon sweep over the pose graph"),
    ("policy", "average_entropy", "heuristics.information_gain:AverageEntropy", "IG: mean entropy along the rays"),
    ("policy", "occlusion_aware", "heuristics.information_gain:OcclusionAware", "IG: visibility-weighted entropy"),
    ("policy", "unobserved_voxel", "heuristics.information_gain:UnobservedVoxel", "IG: count of unknown voxels"),
    ("policy", "unobserved_entropy", "heuristics.information_gain:UnobservedEntropy",
     "IG: visibility-weighted entropy of unknown voxels"),
    ("policy", "rear_side_voxel", "heuristics.information_gain:RearSideVoxel",
     "IG: unknown voxels just in front of occupied ones"),
    ("policy", "rear_side_entropy", "heuristics.information_gain:RearSideEntropy",
     "IG: entropy of unknown runs that end at an occupied voxel"),
]
_BUILTINS += [("metric", name, f"harness.belief.metrics:{name.upper()}", description) for name, description in [
    ("average_entropy", "mean entropy along the rays"), ("occlusion_aware", "visibility-weighted entropy"),
    ("unobserved_voxel", "count of unknown voxels"),
    ("unobserved_entropy", "visibility-weighted entropy of unknown voxels"),
    ("rear_side_voxel", "unknown voxels just in front of occupied ones"),
    ("rear_side_entropy", "entropy of unknown runs that end at an occupied voxel")]]
for _kind, _id, _ep, _desc in _BUILTINS:
    register(_kind, _id, _ep, _desc)


BUILT_IN_PACKAGES = ("harness", "heuristics", "learners", "oracles", "worlds")  # keyed by their version fields


def plugin_package(kind: str, id: str) -> str | None:
    """The top-level package of a plug-in's entry point; None for a built-in (or an id that
    names no entry point)."""
    entry_point = _REGISTRY.get(kind, {}).get(id).entry_point if id in _REGISTRY.get(kind, {}) else id
    top = entry_point.partition(":")[0].split(".")[0]
    return None if ":" not in entry_point or top in BUILT_IN_PACKAGES else top


def code_hash(kind: str, id: str) -> str | None:
    """A hash of the source of the module (or the whole package) a plug-in's entry point
    lives in, found without importing it: part of the keys of what the plug-in makes
    (instances, models, episodes), so an edit reruns what it affects. None for the
    built-in plug-ins, whose stored results are keyed by version fields instead."""
    top = plugin_package(kind, id)
    return None if top is None else _source_hash(top, tuple(plugin_dirs()))


def module_location(top: str, folders=()):
    """The file of the top-level module `top`, or its package's folder, as found in
    `folders`, then on this process's path, without importing it; None if not a file."""
    import importlib.machinery
    from pathlib import Path

    spec = importlib.machinery.PathFinder.find_spec(top, [*map(str, folders), *sys.path])
    if spec is None or not spec.origin or spec.origin in ("built-in", "frozen"):
        return None
    return Path(spec.origin).parent if spec.submodule_search_locations else Path(spec.origin)


@functools.lru_cache(maxsize=256)
def _source_hash(top: str, folders: tuple) -> str | None:
    import hashlib

    location = module_location(top, folders)
    if location is None:
        return None
    if location.is_dir():
        files, root = sorted(p for p in location.rglob("*.py") if "__pycache__" not in p.parts), location
    else:
        files, root = [location], location.parent
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]
