"""The feature matrix of every feasible candidate of a state: what the learned policies
regress on, computed from the observation alone (belief + state). Two named sets
(docs/policies.md, "Feature sets"): `paper`, the paper's `f = [f_IG, f_mot]` (15
columns), and `extended`, which adds what the motion-penalised heuristics compare: the
travel distance to the candidate, that distance against the remaining budget, the budget
left after the move, the share of nodes still reachable after it, each metric and the
distance normalised over the state's feasible candidates, and the heuristics' own scores
`m/sum(m) - lambda d/sum(d)` (32 columns)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kernels import METRICS
from ..contracts.policy import Observation

MOTION = ("travel_used", "dx_cam", "dy_cam", "dz_cam", "rot_x", "rot_y", "rot_z", "step_fraction",
          "budget_left_fraction")
FEATURES = METRICS + MOTION
RELATIVE = tuple(f"{m}_relative" for m in METRICS)
EXTENDED = ("distance", "distance_over_budget_left", "budget_left_after", "reachable_after",
            "distance_share") + tuple(f"{m}_share" for m in METRICS) + tuple(f"{m}_score" for m in METRICS)
FEATURE_SETS = ("paper", "extended")
DEFAULT_CONSTRAINED_LAMBDA = 0.5  # the heuristics' motion penalty when there is a budget


def default_penalty(budget) -> float:
    """The information-gain heuristics' default lambda: 0.5 with a travel budget, else 0."""
    return DEFAULT_CONSTRAINED_LAMBDA if budget is not None else 0.0


def shares(values: np.ndarray, total) -> np.ndarray:
    """`values / total` column-wise, 0 where the total is 0 (the heuristics' normalisation)."""
    total = np.asarray(total, float)
    return np.divide(values, total, out=np.zeros(np.shape(values)), where=total > 0)


def heuristic_scores(values: np.ndarray, distance: np.ndarray, motion_penalty: float,
                     value_total=None, distance_total=None) -> np.ndarray:
    """The information-gain heuristics' score of candidate nodes, `m/sum(m) - lambda
    d/sum(d)`: `values` (k,) or (k, M) their metric values (one column per metric),
    `distance` (k,) their metres from the current node, `motion_penalty` lambda. The sums
    are `value_total` and `distance_total` (default: over the given candidates, where
    those are the feasible nodes); a share of a zero sum is 0. The heuristics, the
    extended features and the learners' labelled-action strata all score with this."""
    metric_share = shares(values, values.sum(axis=0) if value_total is None else value_total)
    if not motion_penalty:
        return metric_share
    return penalised(metric_share, shares(distance, distance.sum() if distance_total is None else distance_total),
                     motion_penalty)


def penalised(metric_share: np.ndarray, distance_share: np.ndarray, motion_penalty: float) -> np.ndarray:
    """`metric_share - lambda distance_share` (the heuristics' score from its two shares)."""
    return metric_share - motion_penalty * (distance_share if np.ndim(metric_share) == 1 else distance_share[:, None])


def extended_features(obs: Observation, candidates: np.ndarray, ig: np.ndarray, ig_feasible: np.ndarray,
                      motion_penalty: float | None = None) -> np.ndarray:
    """(k, 17) the `extended` columns past the paper's 15 (`EXTENDED` names them). `ig` is
    the candidates' metrics and `ig_feasible` every feasible candidate's (the sums the
    heuristics normalise by); `motion_penalty` is lambda (default: the heuristics')."""
    graph = obs.graph
    distances = graph.distances
    feasible = np.flatnonzero(obs.feasible)
    distance = distances[obs.current, candidates]
    k, n = len(candidates), len(distances)
    unvisited = np.ones(n, bool)
    unvisited[list(obs.visited)] = False
    if obs.budget is None:
        left = np.full(k, np.inf)
        over_left = np.zeros(k)
        left_after = np.ones(k)
        reach = np.full(k, unvisited.sum() - 1, float)
    else:
        budget_left = max(obs.budget - obs.travel, 0.0)
        left = budget_left - distance
        over_left = distance / budget_left if budget_left > 0 else np.ones(k)
        left_after = np.maximum(left, 0.0) / obs.budget
        reach = ((distances[candidates][:, unvisited] <= left[:, None] + 1e-9).sum(axis=1)
                 - unvisited[candidates]).astype(float)
    reach /= max(n - 1, 1)
    distance_share = shares(distance, distances[obs.current, feasible].sum())
    metric_share = shares(ig, ig_feasible.sum(axis=0))
    motion_penalty = default_penalty(obs.budget) if motion_penalty is None else motion_penalty
    scores = penalised(metric_share, distance_share, motion_penalty)
    return np.column_stack([distance, over_left, left_after, reach, distance_share, metric_share, scores])


def motion_features(obs: Observation, candidates: np.ndarray) -> np.ndarray:
    """(k, 9): travel used; translation to each candidate in the current camera frame (3);
    relative rotation as axis-angle (3); t / T; remaining budget fraction (1 without budget)."""
    graph = obs.graph
    current = obs.current
    rotation = graph.rotations[current]
    translation = (graph.positions[candidates] - graph.positions[current]) @ rotation
    relative = np.einsum("ji,kjl->kil", rotation, graph.rotations[candidates])
    from scipy.spatial.transform import Rotation  # here: scipy.spatial is 25 MB that every policy process and
    # fork server would hold (and copy in each fork) for the learners' motion features alone

    rotvec = Rotation.from_matrix(relative).as_rotvec()
    k = len(candidates)
    budget_left = 1.0 if obs.budget is None else max(0.0, (obs.budget - obs.travel) / obs.budget)
    return np.column_stack([np.full(k, obs.travel), translation, rotvec, np.full(k, obs.t / obs.horizon),
                            np.full(k, budget_left)])


def ig_features(obs: Observation, candidates: np.ndarray) -> np.ndarray:
    """(k, 6) information-gain metrics of the candidates on the observation's belief."""
    if obs.belief is None:
        raise ValueError("the observation carries no belief (the policy must set needs_belief = True)")
    return obs.belief.ig_nodes(candidates)


@dataclass(frozen=True)
class FeatureSpec:
    """Which columns a feature matrix holds, in this order: the named set `features`
    (`FEATURE_SETS`: the paper's 15 columns; `extended` adds the 17 `EXTENDED` ones, whose
    heuristic scores use `motion_penalty` as lambda, None: the heuristics' default for the
    problem), with `relative` each metric divided by its largest value over the state's
    feasible candidates, then one column per plug-in metric id in `metrics`. A learner's
    options and the Gymnasium environment's name one; a trained policy keeps its own."""

    features: str = "paper"
    relative: bool = False
    metrics: tuple[str, ...] = ()
    motion_penalty: float | None = None

    def __post_init__(self):
        if self.features not in FEATURE_SETS:
            raise ValueError(f"unknown feature set {self.features!r} (known: {', '.join(FEATURE_SETS)})")
        object.__setattr__(self, "metrics", tuple(self.metrics))

    def names(self) -> tuple[str, ...]:
        """The columns, in order."""
        return (FEATURES + (EXTENDED if self.features == "extended" else ()) + (RELATIVE if self.relative else ())
                + self.metrics)


PAPER_FEATURES = FeatureSpec()


def feature_matrix(obs: Observation, candidates: np.ndarray | None = None,
                   spec: FeatureSpec = PAPER_FEATURES):
    """(candidates (k,), features (k, F)) for the feasible candidates (or those given),
    the columns `spec` names (`FeatureSpec`; default: the paper's 15)."""
    if candidates is None:
        candidates = np.flatnonzero(obs.feasible)
    candidates = np.asarray(candidates, dtype=np.int64)
    width = len(spec.names())
    relative, features = spec.relative, spec.features
    if len(candidates) == 0:
        return candidates, np.zeros((0, width))
    ig = ig_features(obs, candidates)
    columns = [ig, motion_features(obs, candidates)]
    if relative or features == "extended":
        feasible = np.flatnonzero(obs.feasible)
        ig_feasible = ig if np.array_equal(feasible, candidates) else ig_features(obs, feasible)
    if features == "extended":
        columns.append(extended_features(obs, candidates, ig, ig_feasible, spec.motion_penalty))
    if relative:
        scale = ig_feasible.max(axis=0)
        columns.append(np.divide(ig, scale, out=np.zeros_like(ig), where=scale > 0))
    if spec.metrics:
        columns.append(obs.belief.metric_values(candidates, spec.metrics))
    return candidates, np.hstack(columns)


def feature_names(spec: FeatureSpec = PAPER_FEATURES) -> tuple[str, ...]:
    """The columns of `feature_matrix` with `spec`, in order (`FeatureSpec.names`)."""
    return spec.names()


def gym_observation(obs: Observation, belief_grid: bool = False, spec: FeatureSpec = PAPER_FEATURES,
                    measurement: bool = False) -> dict:
    """The observation of the Gymnasium environment (and of `gym_policy` agents), from what
    a non-clairvoyant policy sees: `features` (|A|, F) float32, row i the features of node i
    (the columns `spec` names; zeros where node i is not feasible), `action_mask` (|A|,) int8 of the
    feasible nodes, with `belief_grid` the occupancy probabilities as the grid's shape, and
    with `measurement` the current node's measurement (`measurement_observation`)."""
    n = len(obs.feasible)
    candidates, values = feature_matrix(obs, spec=spec)
    matrix = np.zeros((n, len(spec.names())), np.float32)
    matrix[candidates] = values
    out = {"features": matrix, "action_mask": obs.feasible.astype(np.int8)}
    if belief_grid:
        out["belief"] = obs.belief.prob.reshape(tuple(obs.belief.grid.shape)).astype(np.float32)
    if measurement:
        out.update(measurement_observation(obs))
    return out


def measurement_observation(obs: Observation) -> dict:
    """What the sensor returned at the current node, as Gymnasium arrays: `ranges`, the
    depth image as metres along each pixel's ray (`image_shape`; max range where nothing
    was hit), `hit` (same shape, int8), `points` (R, 3) float32, the ends of the rays in
    the world frame (the observed point cloud of this step where `hit`), and `pose` (4, 4)
    float32, the sensor's camera-to-world transform."""
    last = obs.measurements[-1]
    position, rotation = obs.graph.positions[last.node], obs.graph.rotations[last.node]
    ranges = np.minimum(np.asarray(last.ranges, np.float32), np.float32(obs.max_range))
    shape = tuple(obs.image_shape) if obs.image_shape else ranges.shape
    pose = np.eye(4, dtype=np.float32)
    pose[:3, :3], pose[:3, 3] = rotation, position
    points = position + (np.asarray(obs.directions) @ np.asarray(rotation).T) * ranges[:, None].astype(float)
    return {"ranges": ranges.reshape(shape), "hit": np.asarray(last.hit).astype(np.int8).reshape(shape),
            "points": points.astype(np.float32), "pose": pose}
