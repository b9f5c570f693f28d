"""`lawnmower`: a non-adaptive sweep. Nodes are ordered once per episode in boustrophedon
order (bands along y, alternating direction in x, starting from the band of the start
node); each step takes the next feasible node of that order. A floor baseline."""

from __future__ import annotations

import numpy as np

from harness import NoParams, Observation, Policy


def sweep_order(positions: np.ndarray, start: int) -> np.ndarray:
    """Boustrophedon order of node indices over (x, y), rotated to begin at `start`'s band."""
    xy = positions[:, :2]
    extent = np.ptp(xy, axis=0)
    bands = max(1, int(round(np.sqrt(len(xy)) / 2)))
    width = extent[1] / bands if extent[1] > 0 else 1.0
    band = np.minimum(((xy[:, 1] - xy[:, 1].min()) / width).astype(int), bands - 1)
    key_x = np.where(band % 2 == 0, xy[:, 0], -xy[:, 0])
    order = np.lexsort((np.arange(len(xy)), key_x, band))
    first = int(np.flatnonzero(order == start)[0])
    return np.roll(order, -first)


class Lawnmower(Policy):
    Params = NoParams

    def reset(self, rng, graph, problem) -> None:
        super().reset(rng, graph, problem)
        self.order_ = sweep_order(graph.positions, graph.start)

    def act(self, obs: Observation, world=None) -> int:
        feasible = obs.feasible[self.order_]
        return int(self.order_[np.argmax(feasible)])
