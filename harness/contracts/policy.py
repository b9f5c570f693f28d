"""The policy plug-in contract, and what a policy is allowed to see.

A non-clairvoyant policy's `act` receives only an `Observation`: the pose graph geometry,
the state and the measurements received so far (and, with `needs_belief`, the occupancy
belief). It holds copies, never a reference to the `Instance` or the scene. Only a policy
with `clairvoyant = True` also receives a `GroundTruth` of the true coverage."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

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
        """The number of nodes |A|."""
        return len(self.positions)


@dataclass(frozen=True)
class Measurement:
    """What the sensor returned at `node`: per ray the range (metres) and whether it hit."""

    node: int
    ranges: np.ndarray   # (R,) float32
    hit: np.ndarray      # (R,) bool


METRIC_COLUMNS = ("average_entropy", "occlusion_aware", "unobserved_voxel", "unobserved_entropy",
                  "rear_side_voxel", "rear_side_entropy")  # the columns of `Belief.ig_nodes`, in order


@runtime_checkable
class Belief(Protocol):
    """The occupancy belief a policy with `needs_belief = True` receives as `obs.belief`,
    built by the harness from the measurements alone (no world content): log-odds
    occupancy over a voxel grid, every measurement integrated in order. Arrays are over
    the grid's voxels by linear index (`grid.index`)."""

    grid: object          # the voxel grid: lo (3,), voxel_size, shape (3,), size, index(points), centres(ids)
    prob: np.ndarray      # (grid.size,) occupancy probability per voxel (the prior where unknown)
    known: np.ndarray     # (grid.size,) bool: touched by a ray

    @property
    def occupied(self) -> np.ndarray:
        """(grid.size,) bool: known and above the occupancy threshold."""

    @property
    def free(self) -> np.ndarray:
        """(grid.size,) bool: known and below 0.5."""

    def ig_nodes(self, nodes: np.ndarray) -> np.ndarray:
        """The information-gain metrics of pose-graph nodes.

        Args:
            nodes: (V,) node indices.

        Returns:
            (V, 6) float array, columns `harness.METRICS` in that order: each metric summed
            over the node's rays (the belief's ray subsample, its IG range).
        """

    def metric_values(self, nodes: np.ndarray, names: list[str]) -> np.ndarray:
        """The values of metrics by name, built-in or plug-in (`harness.Metric`).

        Args:
            nodes: (V,) node indices.
            names: metric ids, in the order of the columns wanted.

        Returns:
            (V, len(names)) float array.
        """


@dataclass(frozen=True)
class Observation:
    """Everything a non-clairvoyant policy may use at step `t`.

    Attributes:
        t: the step, 0 before the first move.
        horizon: T, the number of steps of the episode.
        budget: the travel budget in metres, None where unbudgeted.
        visited: the nodes visited so far, the start first; `current` is the last.
        travel: metres travelled so far.
        feasible: (n,) bool, the nodes the policy may choose now (unvisited, within the
            budget's reach).
        graph: the pose graph's geometry (`GraphView`): positions, rotations, distances.
        directions: (R, 3) the sensor's ray directions in its own frame.
        max_range: the sensor's range in metres.
        measurements: one `Measurement` per visited node, in order.
        belief: the occupancy belief (`Belief`) for a policy with `needs_belief`, else None.
        image_shape: the sensor's image shape, (H, W) for a depth camera, (R,) for a laser;
            a measurement's R rays are its pixels in row-major order.
    """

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
    belief: Belief | None = None  # an occupancy belief when the policy asks for one
    image_shape: tuple | None = None  # the sensor's image shape (its R rays row-major)

    @property
    def current(self) -> int:
        """The node the robot is at (the last visited)."""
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
    # a built-in policy that imports code its parameters name (`gym_policy`'s agent): in a
    # suite with plug-ins its processes hold them (a learner's too: its model may unpickle a
    # plug-in's class); every other built-in policy's process imports no plug-in
    loads_code: bool = False
    # roles in a report (docs/results.md): the floor normalised scores start from (0) and
    # the headroom is measured above; the problem kinds a clairvoyant oracle is the ceiling
    # (1) of, first choice for those, any other oracle's fallback elsewhere
    floor: bool = False
    normalises: tuple = ()
    Params = None

    def __init__(self, **params):
        self.params = self.Params(**params) if self.Params is not None else None

    def reset(self, rng: np.random.Generator, graph: GraphView, problem: Problem) -> None:
        """Start an episode; a subclass that overrides it calls `super().reset(...)`.

        Args:
            rng: the episode's random generator (derived from the root seed): the only
                source of randomness a policy may use, so that episodes repeat.
            graph: the pose graph's geometry (positions, rotations, distances).
            problem: the episode's problem: its horizon, budget and feasibility rule.
        """
        self.rng = rng

    def act(self, obs: Observation, world: GroundTruth | None = None) -> int:
        """Choose the next node.

        Args:
            obs: what the robot knows at this step (`Observation`).
            world: the true world (`GroundTruth`), given to clairvoyant policies only;
                None for every other.

        Returns:
            The index of a node with `obs.feasible[node]` True.
        """
        raise NotImplementedError
