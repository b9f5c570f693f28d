"""Reading a suite file: parse the YAML, validate it against the schema
(`harness.spec.config`), then the semantic checks that need the registry (ids, plug-in
parameters, sizes) and the defaults each world generator declares. Every failure is a
one-line `ConfigError` naming the place in the file."""

from __future__ import annotations

import sys
from pathlib import Path

import yaml
from pydantic import ValidationError

from .. import registry
from .config import (MAX_GRID_VOXELS, DatasetSpec, PolicySpec, PoseGraphSpec, ProblemSpec, ResolvedDataset,
                     ResolvedSuite, SensorSpec, Suite)
from .candidates import is_trained
from .config import stable_hash
from ..files import files_fingerprint
from ..errors import ConfigError, HarnessError, UnknownId, shorten
from .memory import check_memory
from ..containment.plugin_probe import PluginSet, load_plugins
from ..containment.bwrap import check_sandbox
from .validation import LOOSE_PARAMS, format_validation_error, is_loose, policy_params, validate_params, warn_if_loose

__all__ = ["LOOSE_PARAMS", "format_validation_error", "is_loose", "load_suite", "policy_params", "resolve_dataset",
           "resolve_suite", "warn_if_loose"]


def _sensor_params(spec: SensorSpec | None, dimension: int, where: str) -> dict:
    kind = spec.kind if spec is not None else ("depth_camera" if dimension == 3 else "planar_laser")
    registry.check_known("sensor", kind, f"{where}.kind")
    sensor_cls = registry.resolve("sensor", kind, f"{where}.kind")
    if not (isinstance(sensor_cls, type) and hasattr(sensor_cls, "render_prepared") and hasattr(sensor_cls, "Params")):
        raise ConfigError(f"{where}.kind", "is not a sensor class", kind)
    if getattr(sensor_cls, "dimension", dimension) != dimension:
        raise ConfigError(f"{where}.kind", f"sensor {kind!r} is for {sensor_cls.dimension}D worlds, "
                                            f"the dataset is {dimension}D", None)
    params = validate_params(sensor_cls.Params, spec.params if spec else {}, where)
    return {"kind": kind, **params}


def resolve_dataset(ds: DatasetSpec, suite: Suite | None, where: str = "datasets[0]",
                    base_dir: str | None = None) -> ResolvedDataset:
    """Fill a dataset's defaults from the world generator and the suite. Relative input
    paths in the world's params are taken from `base_dir` (the suite file's folder)."""
    from ..contracts.world import WorldGenerator

    registry.check_known("world", ds.world, f"{where}.world")
    world = registry.resolve("world", ds.world, f"{where}.world")
    if not isinstance(world, WorldGenerator):
        raise ConfigError(f"{where}.world", "entry point is not a WorldGenerator", ds.world)
    if world.record is not None and ds.dimension != 3:
        raise ConfigError(f"{where}.dimension", f"world {ds.world!r} is a recorded 3D sequence; it has no 2D version",
                          ds.dimension)
    if world.record is not None and ds.pose_graph is not None:
        raise ConfigError(f"{where}.pose_graph", f"world {ds.world!r} is recorded: its frames are the pose graph "
                                                 "(set its params' poses and subsample instead)")
    if ds.dimension not in world.dimensions and (ds.pose_graph is None or ds.voxel_size is None):
        raise ConfigError(f"{where}.dimension", f"world {ds.world!r} declares no default pose graph and voxel size "
                                                f"for {ds.dimension}D (it has {list(world.dimensions)}); give "
                                                "pose_graph and voxel_size", ds.dimension)
    warn_if_loose(world.Params, "world", ds.world)
    params = validate_params(world.Params, ds.params, f"{where}.params", base_dir)
    data = None
    if world.inputs is not None:
        try:
            data = files_fingerprint(world.inputs(params))
        except OSError as exc:
            raise ConfigError(f"{where}.params", f"cannot read an input file ({exc})") from None
    if ds.pose_graph is not None:
        pose_graph = ds.pose_graph
    else:
        pose_graph = PoseGraphSpec(**world.pose_graph[ds.dimension])
    sensor = _sensor_params(ds.sensor or (suite.sensor if suite else None), ds.dimension,
                            f"{where}.sensor" if ds.sensor else "sensor")
    problem = ds.problem or (suite.problem if suite else ProblemSpec(T=5))
    voxel_size = ds.voxel_size or world.voxel_size[ds.dimension]
    return ResolvedDataset(name=ds.name, world=ds.world, params=params, dimension=ds.dimension,
                           pose_graph=pose_graph, voxel_size=voxel_size, sensor=sensor, problem=problem,
                           train=ds.train, test=ds.test, data=data, train_from=ds.train_from)




def resolve_suite(suite: Suite, plugin_dirs=(), base_dir: str | None = None) -> ResolvedSuite:
    """Semantic checks that need the registry; fills defaults. `plugins:` modules are
    looked for in `plugin_dirs` (the suite file's folder) first; relative input paths of
    world params are taken from `base_dir` (the suite file's folder)."""
    if suite.plugins and plugin_dirs:
        registry.add_plugin_dirs(plugin_dirs)
    probe = load_plugins(plugin_set(suite), keep_probe=True)
    try:
        return _resolve(suite, base_dir)
    finally:
        if probe is not None:
            probe.close()


_SAID: set = set()


def plugin_set(suite: Suite) -> PluginSet:
    """The suite's plug-ins and how they are imported: in-process without isolation, else
    described in a contained child first (sandboxed where bubblewrap runs; `isolation:
    sandbox` is refused where it cannot, and `process` says once that it runs unsandboxed)."""
    if suite.sealed:
        _check_sealable(suite)
    if suite.isolation == "none":
        return PluginSet(tuple(suite.plugins), None)
    why = check_sandbox(required=suite.isolation == "sandbox")
    if why is not None and why not in _SAID:
        _SAID.add(why)
        print(f"warning: isolation: policies run in plain processes, not sandboxed: {why}", file=sys.stderr)
    return PluginSet(tuple(suite.plugins), why is None, suite.sealed)


def _check_sealable(suite: Suite) -> None:
    """A sealed run keeps plug-in code from the key and the test split: its policies and
    its training run sandboxed, on this machine."""
    if suite.isolation == "none":
        raise ConfigError("sealed", "a sealed run needs isolated policies (isolation: process or sandbox, not "
                                    "none)", True)
    why = check_sandbox(required=False)
    if why is not None:
        raise ConfigError("sealed", f"a sealed run needs the sandbox: {why}", True)
    if suite.executor.kind != "local":
        raise ConfigError("sealed", "a sealed run trains and plays on the local executor only", True)


def _resolve(suite: Suite, base_dir: str | None) -> ResolvedSuite:
    names = [d.name for d in suite.datasets]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise ConfigError(f"datasets[{i}].name", "duplicate dataset name", name)
    datasets = [resolve_dataset(ds, suite, f"datasets[{i}]", base_dir) for i, ds in enumerate(suite.datasets)]
    for i, ds in enumerate(datasets):
        _check_grid_size(ds, f"datasets[{i}]")
        if ds.train_from is not None:
            where = f"datasets[{i}].train_from"
            if ds.train_from not in names:
                raise UnknownId("dataset", ds.train_from, names, where)
            source = datasets[names.index(ds.train_from)]
            if source.name == ds.name:
                raise ConfigError(where, "a dataset cannot train from itself", ds.train_from)
            if source.train_from is not None:
                raise ConfigError(where, f"dataset {source.name!r} trains from another one itself "
                                         "(name the dataset that has the train split)", ds.train_from)
            if ds.train:
                raise ConfigError(f"datasets[{i}].train", "a dataset with train_from has no train split of its own "
                                                          "(give train: 0)", ds.train)
    policies = []
    labels, specs = [], {}
    registry.check_known("executor", suite.executor.kind, "executor.kind")
    for i, spec in enumerate(suite.policies):
        where = f"policies[{i}]"
        registry.check_known("policy", spec.id, f"{where}.id")
        policy_cls = registry.resolve("policy", spec.id, f"{where}.id")
        params = policy_params(policy_cls, spec.id, spec.params, where)
        if spec.label in labels:
            raise ConfigError(f"{where}", "duplicate policy name (give it a distinct 'name')", spec.label)
        same = stable_hash({"id": spec.id, "params": params})
        if same in specs:
            raise ConfigError(f"{where}", f"same id and parameters as policies[{specs[same]}] under another name "
                                          "(the two columns would be one run)", spec.label)
        for j, name in enumerate(spec.datasets or []):
            if name not in names:
                raise UnknownId("dataset", name, names, f"{where}.datasets[{j}]")
        if is_trained(spec):
            for d_index, dataset in enumerate(datasets):
                if not spec.runs_on(dataset.name):
                    continue
                if dataset.train_from is not None:  # trained on the named dataset's split
                    d_index = names.index(dataset.train_from)
                    dataset = datasets[d_index]
                if dataset.train < 1:
                    raise ConfigError(f"datasets[{d_index}].train", f"{spec.label!r} is trained or tuned: it needs "
                                                                     "at least one train world", dataset.train)
        elif spec.seeds > 1:
            raise ConfigError(f"{where}.seeds", f"{spec.label!r} is not trained: its replicates would be one "
                                                "policy played again (seeds is for learners and tuned policies)",
                              spec.seeds)
        labels.append(spec.label)
        specs[same] = i
        policies.append(PolicySpec(id=spec.id, name=spec.name, params=params, datasets=spec.datasets,
                                   seeds=spec.seeds))
    for i, pair in enumerate(suite.report.compare):
        for name in pair:
            if name not in labels:
                raise UnknownId("policy name", name, labels, f"report.compare[{i}]")
    resolved = ResolvedSuite(suite=suite, datasets=datasets, policies=policies)
    if suite.limits.check_memory:
        extents = {}
        for ds in datasets:
            extent = getattr(registry.resolve("world", ds.world), "extent", None)
            if extent is not None:
                extents[ds.name] = extent(ds.params, ds.dimension)
        check_memory(resolved, extents)
    return resolved


def _check_grid_size(ds: ResolvedDataset, where: str) -> None:
    world = registry.resolve("world", ds.world)
    extent = getattr(world, "extent", None)
    if extent is None:
        return
    size = extent(ds.params, ds.dimension)
    voxels = 1
    for axis, length in enumerate(size):
        if ds.dimension == 2 and axis == 2:
            continue
        voxels *= max(1, int(length / ds.voxel_size))
    if voxels > MAX_GRID_VOXELS:
        raise ConfigError(f"{where}.voxel_size", f"the grid would have {voxels:,} voxels "
                                                 f"(at most {MAX_GRID_VOXELS:,})", ds.voxel_size)


MAX_SUITE_BYTES = 1_000_000


class _SuiteLoader(yaml.SafeLoader):
    """Safe YAML without anchors and aliases (an alias bomb expands exponentially once
    validated) and without duplicate keys (the last one would win silently)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.MarkedYAMLError(problem="anchors and aliases (*name) are not supported in suite files",
                                       problem_mark=event.start_mark)
        node = super().compose_node(parent, index)
        if getattr(node, "anchor", None) is not None:
            raise yaml.MarkedYAMLError(problem="anchors (&name) are not supported in suite files",
                                       problem_mark=node.start_mark)
        return node

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if isinstance(key, (str, int, float, bool)) and key in seen:
                raise yaml.MarkedYAMLError(problem=f"duplicate key {shorten(key)}", problem_mark=key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def parse_yaml(text: str, where: str):
    """The YAML document in `text`; a one-line `ConfigError` naming the line otherwise."""
    try:
        return yaml.load(text, Loader=_SuiteLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(where, f"not valid YAML{at}: {getattr(exc, 'problem', exc)}") from None


def load_suite(path: str | Path, sealed: bool = False) -> ResolvedSuite:
    """Read, validate and resolve a suite file (with `sealed`, as if it said `sealed:
    true`); raises `HarnessError` with one line."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(str(path), "no such suite file")
    if path.is_dir():
        raise ConfigError(str(path), "is a directory, not a suite file")
    try:
        if path.stat().st_size > MAX_SUITE_BYTES:
            raise ConfigError(str(path), f"the suite file is larger than {MAX_SUITE_BYTES // 1000} kB")
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), f"cannot read: {exc}") from None
    data = parse_yaml(text, str(path))
    if data is None:
        raise ConfigError(str(path), "the suite file is empty")
    if not isinstance(data, dict):
        raise ConfigError(str(path), f"expected a mapping of suite keys at the top level, "
                                     f"got {type(data).__name__}")
    try:
        suite = Suite(**{str(k): v for k, v in data.items()})
        if sealed:
            suite = suite.model_copy(update={"sealed": True})
    except ValidationError as exc:
        raise ConfigError(str(path), format_validation_error(exc)) from None
    try:
        return resolve_suite(suite, [str(path.resolve().parent)], str(path.resolve().parent))
    except HarnessError as exc:
        exc.args = (f"{path}: {exc}",)
        raise
