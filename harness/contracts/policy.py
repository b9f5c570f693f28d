"""The policy plug-in contract, and what a policy is allowed to see.

A non-clairvoyant policy's `act` receives only an `Observation`: the pose graph geometry,
the state and the measurements received so far (and, with `needs_belief`, the occupancy
belief). It holds copies, never a reference to the `Instance` or the scene. Only a policy
with `clairvoyant = True` also receives a `GroundTruth` of the true coverage."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .problem import Problem, State


@dataclass(frozen=True)
class GraphView:
    """Pose graph geometry (no world information): positions (n, 3), rotations (n, 3, 3),
    distances (n, n)."""

    positions: np.ndarray
    rotations: np.ndarray
    distances: np.ndarray
    start: int

    @property
    def n(self) -> int:
        return len(self.positions)


@dataclass(frozen=True)
class Measurement:
    """What the sensor returned at `node`: per ray the range (metres) and whether it hit."""

    node: int
    ranges: np.ndarray   # (R,) float32
    hit: np.ndarray      # (R,) bool


@dataclass(frozen=True)
class Observation:
    """Everything a non-clairvoyant policy may use at step `t`."""

    t: int
    horizon: int
    budget: float | None
    visited: tuple[int, ...]
    travel: float
    feasible: np.ndarray          # (n,) bool
    graph: GraphView
    directions: np.ndarray        # (R, 3) sensor-frame ray directions
    max_range: float
    measurements: tuple[Measurement, ...]
    belief: object = None         # an occupancy belief when the policy asks for one

    @property
    def current(self) -> int:
        return self.visited[-1]


@dataclass(frozen=True)
class GroundTruth:
    """The true world, for clairvoyant policies only: covered bitsets (n, words) per node,
    the bitset covered so far, and the normaliser F(V, phi)."""

    node_bits: np.ndarray
    covered: np.ndarray
    visible_count: int
    state: State
    problem: Problem


class Policy:
    """Base class. Parameters go to `__init__` (validated by `Params`, a pydantic model,
    when the class defines one); `reset` is called once per episode with the episode's
    generator; `act` returns a feasible node index."""

    clairvoyant: bool = False
    needs_belief: bool = False
    # a built-in policy whose process only memoizes what its parameters, model and pose graph
    # determine (never what an episode saw) may keep it across a worker's episodes; a
    # plug-in's process is always fresh per episode (docs/isolation.md)
    reuses_process: bool = False
    # roles in a report (docs/results.md): the floor normalised scores start from (0) and
    # the headroom is measured above; the problem kinds a clairvoyant oracle is the ceiling
    # (1) of, first choice for those, any other oracle's fallback elsewhere
    floor: bool = False
    normalises: tuple = ()
    Params = None

    def __init__(self, **params):
        self.params = self.Params(**params) if self.Params is not None else None

    def reset(self, rng: np.random.Generator, graph: GraphView, problem: Problem) -> None:
        self.rng = rng

    def act(self, obs: Observation, world: GroundTruth | None = None) -> int:
        raise NotImplementedError
