"""An example policy plug-in: go to the feasible node closest to the frontier, the known
free voxels next to unknown space in the policy's own belief. It sees only the
observation (`obs.belief`, `obs.graph`, `obs.feasible`), never the world."""

from __future__ import annotations

import numpy as np

from harness import NoParams, Observation, Policy, register


def frontier_voxels(belief) -> np.ndarray:
    """Linear indices of free voxels with an unknown face neighbour."""
    shape = belief.grid.shape
    free = belief.free.reshape(shape)
    unknown = (~belief.known).reshape(shape)
    near_unknown = np.zeros(shape, bool)
    for axis in range(3):
        if shape[axis] > 1:
            near_unknown |= np.roll(unknown, 1, axis) | np.roll(unknown, -1, axis)
    return np.flatnonzero(free & near_unknown)


class Frontier(Policy):
    Params = NoParams
    needs_belief = True  # the harness then keeps `obs.belief` up to date from the measurements

    def act(self, obs: Observation, world=None) -> int:
        candidates = np.flatnonzero(obs.feasible)
        frontier = frontier_voxels(obs.belief)
        if not len(frontier):
            return int(candidates[0])
        centres = obs.belief.grid.centres(frontier[:: max(1, len(frontier) // 2000)])
        positions = obs.graph.positions[candidates]
        distance = np.sqrt(((positions[:, None, :] - centres[None, :, :]) ** 2).sum(-1)).min(axis=1)
        return int(candidates[np.argmin(distance)])  # ties: the lowest node index


register("policy", "frontier", "frontier:Frontier", "the node closest to the known/unknown boundary")
