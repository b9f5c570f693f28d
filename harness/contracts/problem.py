"""The four problem kinds (docs/design.md, "The problem"): horizon `T`, optional travel budget `B`, which
actions are feasible, and the normalised reward."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..spec.config import ProblemSpec


@dataclass
class State:
    """`s_t`: visited nodes in order (the start first), current node, travel used, step."""

    visited: list[int]
    travel: float = 0.0
    t: int = 0

    @property
    def current(self) -> int:
        """The node the robot is at (the last visited)."""
        return self.visited[-1]


@dataclass(frozen=True)
class Problem:
    spec: ProblemSpec
    distances: np.ndarray = field(repr=False)  # (n, n) metres

    @property
    def horizon(self) -> int:
        """T: the number of steps of an episode."""
        return self.spec.T

    @property
    def budget(self) -> float | None:
        """The travel budget in metres; None for an unbudgeted problem."""
        return self.spec.budget

    def feasible(self, state: State) -> np.ndarray:
        """(n,) bool: unvisited nodes reachable within the remaining budget."""
        mask = np.ones(len(self.distances), bool)
        mask[state.visited] = False
        if self.budget is not None:
            mask &= state.travel + self.distances[state.current] <= self.budget + 1e-9
        return mask

    def done(self, state: State) -> bool:
        """Whether the episode has ended in `state`: T steps taken, or no node feasible."""
        return state.t >= self.horizon or not self.feasible(state).any()
