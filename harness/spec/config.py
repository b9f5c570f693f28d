"""The suite schema: frozen pydantic specs (unknown keys rejected) for everything a suite
file names, and the resolved forms with every default filled in. Reading a file and the
checks that need the registry are in `harness.spec.suite`."""

from __future__ import annotations

import hashlib
import json
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, field_validator, model_serializer, model_validator

from ..contracts.params import Params

MAX_GRID_VOXELS = 20_000_000
MAX_NODES = 5_000
RPG_OCCUPIED = 0.8  # rpg_ig semantics: occupied above it (unknown while 0.2 <= P_o <= 0.8)

NAME_PATTERN = r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$"  # names become file and folder names: no leading dot, no /
RESERVED_NAMES = {"con", "prn", "aux", "nul", *(f"com{i}" for i in range(1, 10)), *(f"lpt{i}" for i in range(1, 10))}


Strict = Params  # the suite schema's base is the plug-ins' (frozen, unknown keys refused, finite)


class Unsaid(Strict):
    """A spec whose keys in `UNSAID` leave no trace in its dumps and hashes while they hold
    the value given there: a key added later keeps the hashes made before it existed."""

    UNSAID: ClassVar[dict] = {}

    @model_serializer(mode="wrap")
    def _defaults_unsaid(self, handler):
        data = handler(self)
        if isinstance(data, dict):
            for key, default in self.UNSAID.items():
                if key in data and data[key] == default:
                    data.pop(key)
        return data


def _not_reserved(name: str | None) -> str | None:
    if name is not None and name.split(".")[0].lower() in RESERVED_NAMES:
        raise ValueError(f"{name!r} is a reserved file name")
    return name


class ProblemSpec(Strict):
    kind: Literal["hidden_unc", "hidden_con", "known_unc", "known_con"] = "hidden_unc"
    T: StrictInt = Field(ge=1, le=10_000, description="horizon: number of steps after the start node")
    budget: float | None = Field(None, gt=0, le=1e6, description="travel budget in metres (*_con kinds)")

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
    n: StrictInt | None = Field(None, ge=1, le=MAX_NODES)
    counts: tuple[StrictInt, StrictInt, StrictInt] | None = None
    radius: float | None = Field(None, gt=0, le=1e4)
    elevation: tuple[float, float] = (15.0, 60.0)
    lo: tuple[float, float, float] | None = None
    hi: tuple[float, float, float] | None = None
    look: Literal["centre", "random"] = "centre"
    start: StrictInt = Field(0, ge=0)

    @model_validator(mode="after")
    def _complete(self):
        if self.kind == "grid":
            if self.counts is None:
                raise ValueError("a 'grid' pose graph needs 'counts: [nx, ny, nz]'")
            if min(self.counts) < 1 or self.counts[0] * self.counts[1] * self.counts[2] > MAX_NODES:
                raise ValueError(f"grid counts must be >= 1 with at most {MAX_NODES} nodes in all")
        elif self.n is None:
            raise ValueError(f"a {self.kind!r} pose graph needs 'n' (number of nodes)")
        if not -90.0 <= self.elevation[0] <= self.elevation[1] <= 90.0:
            raise ValueError(f"elevation must be [low, high] degrees with -90 <= low <= high <= 90 "
                             f"(got {list(self.elevation)})")
        if self.lo is not None and self.hi is not None and any(a > b for a, b in zip(self.lo, self.hi)):
            raise ValueError(f"lo must not exceed hi on any axis (got lo {list(self.lo)}, hi {list(self.hi)})")
        if self.start >= self.node_count:
            raise ValueError(f"start node {self.start} is not below the node count {self.node_count}")
        return self

    @property
    def node_count(self) -> int:
        if self.kind == "grid":
            return self.counts[0] * self.counts[1] * self.counts[2]
        return self.n


class DatasetSpec(Unsaid):
    name: str = Field(pattern=NAME_PATTERN, max_length=64)
    world: str
    params: dict[str, Any] = Field(default_factory=dict)
    dimension: Literal[2, 3] = 3
    pose_graph: PoseGraphSpec | None = None
    voxel_size: float | None = Field(None, gt=0, le=10.0)
    sensor: SensorSpec | None = None
    problem: ProblemSpec | None = None
    train: StrictInt = Field(0, ge=0, le=100_000)
    test: StrictInt = Field(ge=1, le=100_000)
    train_from: str | None = Field(None, description="learners and tuned policies use the models trained on this "
                                                     "dataset's train split (e.g. synthetic desks for a recorded "
                                                     "desk); the dataset then has no train split of its own")

    _name = field_validator("name")(_not_reserved)

    UNSAID: ClassVar[dict] = {"train_from": None}


class PolicySpec(Unsaid):
    id: str
    name: str | None = Field(None, pattern=NAME_PATTERN, max_length=64)
    params: dict[str, Any] = Field(default_factory=dict)
    datasets: list[str] | None = Field(None, min_length=1, max_length=1000,
                                       description="run only on these datasets (names); default: all")
    seeds: StrictInt = Field(1, ge=1, le=100, description="replicates of a trained policy: models trained "
                                                         "independently, each with a seed of its own")

    _name = field_validator("name")(_not_reserved)

    UNSAID: ClassVar[dict] = {"datasets": None, "seeds": 1}

    @property
    def label(self) -> str:
        return self.name or self.id

    def runs_on(self, dataset: str) -> bool:
        return self.datasets is None or dataset in self.datasets


class ExecutorSpec(Strict):
    kind: str = Field("local", description="a registered executor id: local, dask or a plug-in's")
    workers: StrictInt | None = Field(None, ge=1, le=1024)
    address: str | None = None
    shared_folder: bool | None = Field(None, description="every worker sees the results folder and cache "
                                                          "(default: only a local cluster's; else sent to them)")


class ReportSpec(Strict):
    ci: Literal["t", "bootstrap"] = "t"
    confidence: float = Field(0.95, gt=0.5, lt=1.0)
    snapshots: list[StrictInt] | None = Field(None, description="steps to show; default 1, T/2, T; [] for none")
    compare: list[tuple[str, str]] = Field(default_factory=list, max_length=200,
                                           description="pairs of policy names to compare on paired differences")
    measure: str = Field("final", description="what tables, comparisons and aggregates score: a measure of "
                                              "docs/results.md (final, auc, surface, fscore, chamfer)")

    @field_validator("measure")
    @classmethod
    def _known_measure(cls, value: str) -> str:
        from .measures import MEASURES

        if value not in MEASURES:
            raise ValueError(f"unknown measure {value!r} (known: {', '.join(MEASURES)})")
        return value


class BeliefSpec(Unsaid):
    """Occupancy belief and information-gain settings (docs/design.md, "The belief and the information-gain metrics"; OctoMap's defaults)."""

    prior: float = Field(0.5, gt=0.0, lt=1.0)
    p_hit: float = Field(0.7, gt=0.5, lt=1.0)
    p_miss: float = Field(0.4, gt=0.0, lt=0.5)
    clamp: tuple[float, float] = (0.12, 0.97)
    occupied_margin: float = Field(0.0, ge=0.0, lt=0.5, description="occupied: P_o > 0.5 + margin")
    ig_rays: tuple[StrictInt, StrictInt] = (24, 18)
    ig_max_range: float | None = Field(None, gt=0.0, le=1e4, description="default: the sensor's max range")
    visibility_stop: float = Field(0.0, ge=0.0, lt=1.0, description="stop a ray once visibility drops below")
    semantics: Literal["rpg_ig"] | None = Field(
        None, description="rpg_ig: the metrics as Isler et al.'s implementation computes them (unknown while "
                          "0.2 <= P_o <= 0.8, occupied above 0.8, ...); default: docs/design.md")

    UNSAID: ClassVar[dict] = {"semantics": None}

    @property
    def rpg_ig(self) -> bool:
        return self.semantics == "rpg_ig"

    @property
    def occupied_above(self) -> float:
        return RPG_OCCUPIED if self.rpg_ig else 0.5 + self.occupied_margin

    @model_validator(mode="after")
    def _ordered(self):
        lo, hi = self.clamp
        if not 0.0 < lo < self.prior < hi < 1.0:
            raise ValueError(f"clamp must satisfy 0 < lo < prior < hi < 1 (got {self.clamp}, prior {self.prior})")
        if min(self.ig_rays) < 1 or self.ig_rays[0] * self.ig_rays[1] > 100_000:
            raise ValueError(f"ig_rays must be positive with at most 100000 rays (got {self.ig_rays})")
        return self


class LimitsSpec(Strict):
    """Limits of an isolated policy's process (docs/isolation.md: a policy past one fails its
    unit; the run goes on; with `isolation: none` none is enforced), and whether the suite's
    memory needs are checked before it runs."""

    step_seconds: float = Field(600.0, gt=0, le=86_400, description="one step's decision, the belief update included")
    episode_seconds: float = Field(7_200.0, gt=0, le=604_800, description="a whole episode's decisions")
    check_memory: bool = Field(True, description="refuse a suite that needs more memory than this machine has")
    memory_gib: float = Field(8.0, gt=0, le=1024, description="a policy process's address space (RLIMIT_AS)")
    tmp_mib: int = Field(1024, ge=1, le=1_048_576, description="its private /tmp and /dev/shm (sandboxed)")
    tasks: int = Field(256, ge=8, le=65_536, description="its processes and threads at once (a pids cgroup)")


class Suite(Unsaid):
    name: str = Field(pattern=NAME_PATTERN, max_length=64)
    seed: StrictInt = Field(0, ge=0, le=2**63 - 1)
    problem: ProblemSpec
    sensor: SensorSpec | None = None
    datasets: list[DatasetSpec] = Field(min_length=1)
    policies: list[PolicySpec] = Field(min_length=1)
    executor: ExecutorSpec = ExecutorSpec()
    report: ReportSpec = ReportSpec()
    belief: BeliefSpec = BeliefSpec()
    plugins: list[str] = Field(default_factory=list, max_length=100)
    isolation: Literal["none", "process", "sandbox"] = Field(
        "process", description="process: each episode of a non-clairvoyant policy in a fresh process, sandboxed "
                               "where bubblewrap runs (docs/isolation.md); sandbox: refused elsewhere; none: in-process")
    limits: LimitsSpec = LimitsSpec()
    sealed: bool = Field(False, description="test-world seeds also depend on a secret key (docs/isolation.md)")

    UNSAID: ClassVar[dict] = {"limits": LimitsSpec().model_dump(), "sealed": False}

    _name = field_validator("name")(_not_reserved)


class ResolvedDataset(Unsaid):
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
    data: str | None = None  # fingerprint of the world's input files (mesh, recording), if any
    train_from: str | None = None  # the dataset whose train split its learners are trained on

    UNSAID: ClassVar[dict] = {"data": None, "train_from": None}

    def instance_spec(self) -> dict:
        """Everything that determines an instance except the world seed (and the contents
        of its input files, when it reads any)."""
        spec = {"world": self.world, "params": self.params, "dimension": self.dimension,
                "pose_graph": self.pose_graph.model_dump(mode="json"), "voxel_size": self.voxel_size,
                "sensor": self.sensor}
        if self.data is not None:
            spec["data"] = self.data
        return spec


def stable_hash(obj: Any, length: int = 16) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


class ResolvedSuite(Strict):
    suite: Suite
    datasets: list[ResolvedDataset]
    policies: list[PolicySpec]  # params validated and defaults filled

    def to_json(self) -> dict:
        return {"suite": self.suite.model_dump(mode="json"),
                **{key: [x.model_dump(mode="json") for x in getattr(self, key)] for key in ("datasets", "policies")}}

    def dataset_of(self, item) -> ResolvedDataset:
        """The dataset of a unit, a planned world or a training (its `dataset_index`)."""
        return self.datasets[item.dataset_index]

    def policy_of(self, item) -> PolicySpec:
        """The policy of a unit or a training (its `policy_index`)."""
        return self.policies[item.policy_index]
