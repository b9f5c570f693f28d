"""Agents for the Gymnasium environment (`harness.gym`) and for `gym_policy` in a suite:
functions from the observation dict to a node index."""

import numpy as np

from harness import feature_names

UNOBSERVED = feature_names().index("unobserved_voxel")


def most_unobserved(obs: dict) -> int:
    """The feasible node whose rays cross the most unknown voxels (ties: lowest index),
    which is what the `unobserved_voxel` heuristic picks without a motion penalty."""
    scores = np.where(obs["action_mask"] == 1, obs["features"][:, UNOBSERVED], -np.inf)
    return int(np.argmax(scores))


class FirstFeasible:
    """A class agent (made by the harness with `agent_params`): the `offset`-th feasible node."""

    def __init__(self, offset: int = 0):
        self.offset = offset

    def predict(self, obs: dict):
        feasible = np.flatnonzero(obs["action_mask"])
        return int(feasible[min(self.offset, len(feasible) - 1)]), None
