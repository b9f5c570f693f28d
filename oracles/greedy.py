"""`oracle_greedy`: clairvoyant one-step reward, `argmax_a |C_a minus covered|` over the
feasible actions (popcount over packed bitsets); ties go to the lowest node index."""

from __future__ import annotations

import numpy as np

from harness import GroundTruth, marginal_gains, NoParams, Observation, Policy


class GreedyOracle(Policy):
    Params = NoParams
    clairvoyant = True
    normalises = ("hidden_unc", "known_unc")

    def act(self, obs: Observation, world: GroundTruth | None = None) -> int:
        gains = marginal_gains(world.node_bits, world.covered).astype(np.float64)
        gains[~obs.feasible] = -1.0
        return int(np.argmax(gains))

    @staticmethod
    def q_values(world: GroundTruth, actions: np.ndarray) -> np.ndarray:
        """The clairvoyant one-step reward of each action, normalised by F(V, phi)."""
        gains = marginal_gains(world.node_bits[np.asarray(actions, dtype=np.int64)], world.covered)
        return gains / max(world.visible_count, 1)
