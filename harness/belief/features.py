"""The feature matrix `f = [f_IG, f_mot]` of every feasible candidate of a state: what the
learned policies regress on, computed from the observation alone (belief + state)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .kernels import METRICS
from ..policy import Observation

MOTION = ("travel_used", "dx_cam", "dy_cam", "dz_cam", "rot_x", "rot_y", "rot_z", "step_fraction",
          "budget_left_fraction")
FEATURES = METRICS + MOTION
RELATIVE = tuple(f"{m}_relative" for m in METRICS)


def motion_features(obs: Observation, candidates: np.ndarray) -> np.ndarray:
    """(k, 9): travel used; translation to each candidate in the current camera frame (3);
    relative rotation as axis-angle (3); t / T; remaining budget fraction (1 without budget)."""
    graph = obs.graph
    current = obs.current
    rotation = graph.rotations[current]
    translation = (graph.positions[candidates] - graph.positions[current]) @ rotation
    relative = np.einsum("ji,kjl->kil", rotation, graph.rotations[candidates])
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


def feature_matrix(obs: Observation, candidates: np.ndarray | None = None, relative: bool = False,
                   metrics: tuple[str, ...] = ()):
    """(candidates (k,), features (k, 15)) for the feasible candidates (or those given).
    With `relative`, six more columns: each metric divided by its largest value over all
    feasible candidates of the state (what the heuristics compare), so 21 in all. Then one
    column per plug-in metric id in `metrics` (`feature_names` gives the order)."""
    if candidates is None:
        candidates = np.flatnonzero(obs.feasible)
    candidates = np.asarray(candidates, dtype=np.int64)
    width = len(feature_names(relative, metrics))
    if len(candidates) == 0:
        return candidates, np.zeros((0, width))
    ig = ig_features(obs, candidates)
    columns = [ig, motion_features(obs, candidates)]
    if relative:
        feasible = np.flatnonzero(obs.feasible)
        scale = ig.max(axis=0) if np.array_equal(feasible, candidates) else ig_features(obs, feasible).max(axis=0)
        columns.append(np.divide(ig, scale, out=np.zeros_like(ig), where=scale > 0))
    if metrics:
        columns.append(obs.belief.metric_values(candidates, metrics))
    return candidates, np.hstack(columns)


def feature_names(relative: bool = False, metrics: tuple[str, ...] = ()) -> tuple[str, ...]:
    """The columns of `feature_matrix`, in order."""
    return FEATURES + (RELATIVE if relative else ()) + tuple(metrics)


def gym_observation(obs: Observation, belief_grid: bool = False, relative: bool = False) -> dict:
    """The observation of the Gymnasium environment (and of `gym_policy` agents), from what
    a non-clairvoyant policy sees: `features` (|A|, F) float32, row i the features of node i
    (`feature_names`; zeros where node i is not feasible), `action_mask` (|A|,) int8 of the
    feasible nodes, and with `belief_grid` the occupancy probabilities as the grid's shape."""
    n = len(obs.feasible)
    candidates, values = feature_matrix(obs, relative=relative)
    features = np.zeros((n, len(feature_names(relative))), np.float32)
    features[candidates] = values
    out = {"features": features, "action_mask": obs.feasible.astype(np.int8)}
    if belief_grid:
        out["belief"] = obs.belief.prob.reshape(tuple(obs.belief.grid.shape)).astype(np.float32)
    return out
