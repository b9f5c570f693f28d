"""`random`: a uniformly random feasible node, from the episode's own generator."""

from __future__ import annotations

import numpy as np

from harness import NoParams, Observation, Policy


class RandomPolicy(Policy):
    Params = NoParams
    floor = True  # the normalised scores' 0 and the headroom's base

    def act(self, obs: Observation, world=None) -> int:
        candidates = np.flatnonzero(obs.feasible)
        return int(candidates[self.rng.integers(len(candidates))])
