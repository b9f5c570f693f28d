"""The suite file: one pydantic schema (unknown keys rejected), then the semantic checks
that need the registry (ids, plug-in parameters, sizes). Every failure is a one-line
`ConfigError` naming the place in the file."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from . import registry
from .errors import ConfigError, HarnessError

MAX_GRID_VOXELS = 20_000_000
MAX_NODES = 5_000


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ProblemSpec(Strict):
    kind: Literal["hidden_unc", "hidden_con", "known_unc", "known_con"] = "hidden_unc"
    T: int = Field(ge=1, le=10_000, description="horizon: number of steps after the start node")
    budget: float | None = Field(None, gt=0, description="travel budget in metres (*_con kinds)")

    @model_validator(mode="after")
    def _budget_matches_kind(self):
        if self.kind.endswith("_con") and self.budget is None:
            raise ValueError(f"problem kind {self.kind!r} needs a 'budget'")
        if self.kind.endswith("_unc") and self.budget is not None:
            raise ValueError(f"problem kind {self.kind!r} takes no 'budget' (use a *_con kind)")
        return self

    @property
    def constrained(self) -> bool:
        return self.kind.endswith("_con")


class SensorSpec(BaseModel):
    """`kind` is a registered sensor id; the other keys are that sensor's parameters."""

    model_config = ConfigDict(extra="allow", frozen=True)
    kind: str

    @property
    def params(self) -> dict:
        return dict(self.model_extra or {})


class PoseGraphSpec(Strict):
    kind: Literal["dome", "uniform", "grid"]
    n: int | None = Field(None, ge=1, le=MAX_NODES)
    counts: tuple[int, int, int] | None = None
    radius: float | None = Field(None, gt=0)
    elevation: tuple[float, float] = (15.0, 60.0)
    lo: tuple[float, float, float] | None = None
    hi: tuple[float, float, float] | None = None
    look: Literal["centre", "random"] = "centre"
    start: int = Field(0, ge=0)

    @model_validator(mode="after")
    def _complete(self):
        if self.kind == "grid":
            if self.counts is None:
                raise ValueError("a 'grid' pose graph needs 'counts: [nx, ny, nz]'")
            if min(self.counts) < 1 or self.counts[0] * self.counts[1] * self.counts[2] > MAX_NODES:
                raise ValueError(f"grid counts must be >= 1 with at most {MAX_NODES} nodes in all")
        elif self.n is None:
            raise ValueError(f"a {self.kind!r} pose graph needs 'n' (number of nodes)")
        if self.start >= self.node_count:
            raise ValueError(f"start node {self.start} is not below the node count {self.node_count}")
        return self

    @property
    def node_count(self) -> int:
        if self.kind == "grid":
            return self.counts[0] * self.counts[1] * self.counts[2]
        return self.n


class DatasetSpec(Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=64)
    world: str
    params: dict[str, Any] = Field(default_factory=dict)
    dimension: Literal[2, 3] = 3
    pose_graph: PoseGraphSpec | None = None
    voxel_size: float | None = Field(None, gt=0)
    sensor: SensorSpec | None = None
    problem: ProblemSpec | None = None
    train: int = Field(0, ge=0, le=100_000)
    test: int = Field(ge=1, le=100_000)


class PolicySpec(Strict):
    id: str
    name: str | None = Field(None, pattern=r"^[A-Za-z0-9_.-]+$", max_length=64)
    params: dict[str, Any] = Field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.name or self.id


class ExecutorSpec(Strict):
    kind: Literal["local", "dask"] = "local"
    workers: int | None = Field(None, ge=1, le=1024)
    address: str | None = None


class ReportSpec(Strict):
    ci: Literal["t", "bootstrap"] = "t"
    confidence: float = Field(0.95, gt=0.5, lt=1.0)
    snapshots: list[int] | None = Field(None, description="steps to show; default 1, T/2, T; [] for none")


class BeliefSpec(Strict):
    """Occupancy belief and information-gain settings (DESIGN §3; OctoMap's defaults)."""

    prior: float = Field(0.5, gt=0.0, lt=1.0)
    p_hit: float = Field(0.7, gt=0.5, lt=1.0)
    p_miss: float = Field(0.4, gt=0.0, lt=0.5)
    clamp: tuple[float, float] = (0.12, 0.97)
    occupied_margin: float = Field(0.0, ge=0.0, lt=0.5, description="occupied: P_o > 0.5 + margin")
    ig_rays: tuple[int, int] = (24, 18)
    ig_max_range: float | None = Field(None, gt=0.0, description="default: the sensor's max range")
    visibility_stop: float = Field(0.0, ge=0.0, lt=1.0, description="stop a ray once visibility drops below")

    @model_validator(mode="after")
    def _ordered(self):
        lo, hi = self.clamp
        if not 0.0 < lo < self.prior < hi < 1.0:
            raise ValueError(f"clamp must satisfy 0 < lo < prior < hi < 1 (got {self.clamp}, prior {self.prior})")
        if min(self.ig_rays) < 1 or self.ig_rays[0] * self.ig_rays[1] > 100_000:
            raise ValueError(f"ig_rays must be positive with at most 100000 rays (got {self.ig_rays})")
        return self


class Suite(Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=64)
    seed: int = Field(0, ge=0, le=2**63 - 1)
    problem: ProblemSpec
    sensor: SensorSpec | None = None
    datasets: list[DatasetSpec] = Field(min_length=1)
    policies: list[PolicySpec] = Field(min_length=1)
    executor: ExecutorSpec = ExecutorSpec()
    report: ReportSpec = ReportSpec()
    belief: BeliefSpec = BeliefSpec()
    plugins: list[str] = Field(default_factory=list)


class ResolvedDataset(Strict):
    """A dataset with every default filled in: what determines its instances."""

    name: str
    world: str
    params: dict[str, Any]
    dimension: int
    pose_graph: PoseGraphSpec
    voxel_size: float
    sensor: dict[str, Any]
    problem: ProblemSpec
    train: int
    test: int

    def instance_spec(self) -> dict:
        """Everything that determines an instance except the world seed."""
        return {"world": self.world, "params": self.params, "dimension": self.dimension,
                "pose_graph": self.pose_graph.model_dump(mode="json"), "voxel_size": self.voxel_size,
                "sensor": self.sensor}


def stable_hash(obj: Any, length: int = 16) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


def _location(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "<top level>"


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    errors = exc.errors(include_url=False)
    first = errors[0]
    where = prefix + _location(tuple(p for p in first["loc"] if not str(p).startswith("function-after")))
    message = first["msg"].removeprefix("Value error, ")
    text = f"{where}: {message}"
    if first["type"] not in ("missing", "extra_forbidden") and "input" in first and not isinstance(first["input"], dict):
        text += f" (got {first['input']!r})"
    if first["type"] == "extra_forbidden":
        text = f"{where}: unknown key"
    if len(errors) > 1:
        text += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return text


def _validate_params(model: type[BaseModel], params: dict, where: str) -> dict:
    try:
        return model(**params).model_dump(mode="json")
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, where + ".")) from None
    except TypeError as exc:
        raise ConfigError(where, str(exc)) from None


def _sensor_params(spec: SensorSpec | None, dimension: int, where: str) -> dict:
    kind = spec.kind if spec is not None else ("depth_camera" if dimension == 3 else "planar_laser")
    registry.check_known("sensor", kind, f"{where}.kind")
    sensor_cls = registry.resolve("sensor", kind, f"{where}.kind")
    if getattr(sensor_cls, "dimension", dimension) != dimension:
        raise ConfigError(f"{where}.kind", f"sensor {kind!r} is for {sensor_cls.dimension}D worlds, "
                                            f"the dataset is {dimension}D", None)
    params = _validate_params(sensor_cls.Params, spec.params if spec else {}, where)
    return {"kind": kind, **params}


def resolve_dataset(ds: DatasetSpec, suite: Suite | None, where: str = "datasets[0]") -> ResolvedDataset:
    """Fill a dataset's defaults from the world generator and the suite."""
    from .world import WorldGenerator

    registry.check_known("world", ds.world, f"{where}.world")
    world = registry.resolve("world", ds.world, f"{where}.world")
    if not isinstance(world, WorldGenerator):
        raise ConfigError(f"{where}.world", "entry point is not a WorldGenerator", ds.world)
    params = _validate_params(world.Params, ds.params, f"{where}.params")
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
                           train=ds.train, test=ds.test)


class ResolvedSuite(Strict):
    suite: Suite
    datasets: list[ResolvedDataset]
    policies: list[PolicySpec]  # params validated and defaults filled

    def to_json(self) -> dict:
        return {"suite": self.suite.model_dump(mode="json"),
                "datasets": [d.model_dump(mode="json") for d in self.datasets],
                "policies": [p.model_dump(mode="json") for p in self.policies]}


def resolve_suite(suite: Suite) -> ResolvedSuite:
    """Semantic checks that need the registry; fills defaults."""
    registry.import_plugins(suite.plugins)
    names = [d.name for d in suite.datasets]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise ConfigError(f"datasets[{i}].name", "duplicate dataset name", name)
    datasets = [resolve_dataset(ds, suite, f"datasets[{i}]") for i, ds in enumerate(suite.datasets)]
    for i, ds in enumerate(datasets):
        _check_grid_size(ds, f"datasets[{i}]")
    policies = []
    labels = []
    for i, spec in enumerate(suite.policies):
        where = f"policies[{i}]"
        registry.check_known("policy", spec.id, f"{where}.id")
        policy_cls = registry.resolve("policy", spec.id, f"{where}.id")
        params_model = getattr(policy_cls, "Params", None)
        params = _validate_params(params_model, spec.params, f"{where}.params") if params_model else spec.params
        if spec.label in labels:
            raise ConfigError(f"{where}", "duplicate policy name (give it a distinct 'name')", spec.label)
        labels.append(spec.label)
        policies.append(PolicySpec(id=spec.id, name=spec.name, params=params))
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


def load_suite(path: str | Path) -> ResolvedSuite:
    """Read, validate and resolve a suite file; raises `HarnessError` with one line."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(str(path), "no such suite file")
    if path.is_dir():
        raise ConfigError(str(path), "is a directory, not a suite file")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), f"cannot read: {exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(str(path), f"not valid YAML{at}: {getattr(exc, 'problem', exc)}") from None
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
        return resolve_suite(suite)
    except HarnessError as exc:
        exc.args = (f"{path}: {exc}",)
        raise
