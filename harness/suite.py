"""Reading a suite file: parse the YAML, validate it against the schema
(`harness.config`), then the semantic checks that need the registry (ids, plug-in
parameters, sizes) and the defaults each world generator declares. Every failure is a
one-line `ConfigError` naming the place in the file."""

from __future__ import annotations

import sys
from pathlib import Path

import yaml
from pydantic import BaseModel, ValidationError

from . import registry
from .config import (MAX_GRID_VOXELS, DatasetSpec, PolicySpec, PoseGraphSpec, ProblemSpec, ResolvedDataset,
                     ResolvedSuite, SensorSpec, Suite)
from .candidates import MAX_CANDIDATES, TUNE_KEY, candidate_grid
from .config import stable_hash
from .files import files_fingerprint
from .errors import MAX_ECHO, ConfigError, HarnessError, UnknownId, shorten
from .learner import Learner, is_learner
from .policy import Policy


def _location(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            name = str(part)
            out += ("." if out else "") + (name if len(name) <= 60 else name[:57] + "...")
    return out or "<top level>"


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    errors = exc.errors(include_url=False)
    first = errors[0]
    loc = tuple(p for p in first["loc"] if not str(p).startswith("function-after"))
    where = prefix + _location(loc) if loc else (prefix.rstrip(".") or "<top level>")
    message = first["msg"].removeprefix("Value error, ")[:MAX_ECHO]
    text = f"{where}: {message}"
    if first["type"] not in ("missing", "extra_forbidden") and "input" in first and not isinstance(first["input"], dict):
        text += f" (got {shorten(first['input'])})"
    if first["type"] == "extra_forbidden":
        text = f"{where}: unknown key"
    if len(errors) > 1:
        text += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return text


_WARNED: set = set()
LOOSE_PARAMS = "Params does not refuse unknown keys (a typo would be ignored): subclass harness.params.Params"


def is_loose(model) -> bool:
    """Whether a plug-in's Params class accepts unknown keys."""
    return model is not None and model.model_config.get("extra") != "forbid"


def warn_if_loose(model, kind: str, id: str) -> None:
    """One line on stderr (once per class) when a plug-in's Params accepts unknown keys:
    a typo in the suite would then be ignored silently."""
    if is_loose(model) and model not in _WARNED:
        _WARNED.add(model)
        print(f"warning: {kind} {id!r}: its {LOOSE_PARAMS}", file=sys.stderr)


def _validate_params(model: type[BaseModel], params: dict, where: str, base_dir: str | None = None) -> dict:
    try:
        return model.model_validate(dict(params), context={"base_dir": base_dir}).model_dump(mode="json")
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, where + ".")) from None
    except TypeError as exc:
        raise ConfigError(where, str(exc)) from None


def _sensor_params(spec: SensorSpec | None, dimension: int, where: str) -> dict:
    kind = spec.kind if spec is not None else ("depth_camera" if dimension == 3 else "planar_laser")
    registry.check_known("sensor", kind, f"{where}.kind")
    sensor_cls = registry.resolve("sensor", kind, f"{where}.kind")
    if not (isinstance(sensor_cls, type) and hasattr(sensor_cls, "render_prepared") and hasattr(sensor_cls, "Params")):
        raise ConfigError(f"{where}.kind", "is not a sensor class", kind)
    if getattr(sensor_cls, "dimension", dimension) != dimension:
        raise ConfigError(f"{where}.kind", f"sensor {kind!r} is for {sensor_cls.dimension}D worlds, "
                                            f"the dataset is {dimension}D", None)
    params = _validate_params(sensor_cls.Params, spec.params if spec else {}, where)
    return {"kind": kind, **params}


def resolve_dataset(ds: DatasetSpec, suite: Suite | None, where: str = "datasets[0]",
                    base_dir: str | None = None) -> ResolvedDataset:
    """Fill a dataset's defaults from the world generator and the suite. Relative input
    paths in the world's params are taken from `base_dir` (the suite file's folder)."""
    from .world import WorldGenerator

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
    params = _validate_params(world.Params, ds.params, f"{where}.params", base_dir)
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
    registry.import_plugins(suite.plugins)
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
    for i, spec in enumerate(suite.policies):
        where = f"policies[{i}]"
        registry.check_known("policy", spec.id, f"{where}.id")
        policy_cls = registry.resolve("policy", spec.id, f"{where}.id")
        if not (isinstance(policy_cls, type) and issubclass(policy_cls, (Policy, Learner))):
            raise ConfigError(f"{where}.id", "is not a Policy or Learner class", spec.id)
        params_model = getattr(policy_cls, "Params", None)
        warn_if_loose(params_model, "policy", spec.id)
        if params_model is None and spec.params:
            raise ConfigError(f"{where}.params", f"policy {spec.id!r} takes no parameters", sorted(spec.params))
        grid = candidate_grid(params_model, spec.params)
        if grid is None:
            params = _validate_params(params_model, spec.params, f"{where}.params") if params_model else {}
        elif not grid or len(grid) > MAX_CANDIDATES:
            got = len(grid) if len(grid) <= MAX_CANDIDATES else f"more than {MAX_CANDIDATES}"
            raise ConfigError(f"{where}.params", f"a candidate grid needs 1 to {MAX_CANDIDATES} combinations "
                                                 f"(got {got})")
        else:
            params = {TUNE_KEY: [_validate_params(params_model, c, f"{where}.params") for c in grid]}
        if spec.label in labels:
            raise ConfigError(f"{where}", "duplicate policy name (give it a distinct 'name')", spec.label)
        same = stable_hash({"id": spec.id, "params": params})
        if same in specs:
            raise ConfigError(f"{where}", f"same id and parameters as policies[{specs[same]}] under another name "
                                          "(the two columns would be one run)", spec.label)
        for j, name in enumerate(spec.datasets or []):
            if name not in names:
                raise UnknownId("dataset", name, names, f"{where}.datasets[{j}]")
        if is_learner(policy_cls) or grid is not None:
            for d_index, dataset in enumerate(datasets):
                if not spec.runs_on(dataset.name):
                    continue
                if dataset.train_from is not None:  # trained on the named dataset's split
                    d_index = names.index(dataset.train_from)
                    dataset = datasets[d_index]
                if dataset.train < 1:
                    raise ConfigError(f"datasets[{d_index}].train", f"{spec.label!r} is trained or tuned: it needs "
                                                                     "at least one train world", dataset.train)
        labels.append(spec.label)
        specs[same] = i
        policies.append(PolicySpec(id=spec.id, name=spec.name, params=params, datasets=spec.datasets))
    for i, pair in enumerate(suite.report.compare):
        for name in pair:
            if name not in labels:
                raise UnknownId("policy name", name, labels, f"report.compare[{i}]")
    return ResolvedSuite(suite=suite, datasets=datasets, policies=policies)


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


def load_suite(path: str | Path) -> ResolvedSuite:
    """Read, validate and resolve a suite file; raises `HarnessError` with one line."""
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
    except ValidationError as exc:
        raise ConfigError(str(path), format_validation_error(exc)) from None
    try:
        return resolve_suite(suite, [str(path.resolve().parent)], str(path.resolve().parent))
    except HarnessError as exc:
        exc.args = (f"{path}: {exc}",)
        raise
