"""The per-episode measures a report scores policies by: one table (`MEASURES`), each a
function of a stored episode's row, with its name in `report.measure` and `--measure`, its
column in `scores.csv`, and what it is. A new measure is one entry here."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Measure:
    """A per-episode measure: `of(row)` is its value for a stored episode; `bounds`, the
    range its values lie in, to which a table's interval is clipped. Only a share (bounds
    [0, 1]) has a headroom that can be called saturated."""

    name: str
    column: str
    description: str
    of: Callable[[dict], float]
    bounds: tuple[float, float] = (0.0, 1.0)
    curve: Callable[[dict], list | None] | None = None  # its value after each step t = 0..T (None: none kept)

    @property
    def share(self) -> bool:
        return self.bounds == (0.0, 1.0)


def _final(row: dict) -> float:
    return float(row["final_reward"])


def _auc(row: dict) -> float:
    cumulative = row.get("cumulative", ())
    return float(np.mean(cumulative[1:])) if len(cumulative) > 1 else float(row["final_reward"])


def kept(row: dict, column: str) -> float:
    """A stored episode's value of a column added to the store after it began (visible
    share, Chamfer distance, F-score), NaN where the episode was stored before (its -1)."""
    value = float(row.get(column, -1.0))
    return value if value >= 0 else float("nan")


def _surface(row: dict) -> float:
    return float(row["final_reward"]) * kept(row, "visible_share")


def _stored(column: str, sign: float = 1.0):
    return lambda row: sign * kept(row, column)


def _cumulative(row: dict):
    return row.get("cumulative")


def _surface_curve(row: dict):
    share = kept(row, "visible_share")
    return None if share != share else [c * share for c in row.get("cumulative", ())]


def _stored_steps(column: str, sign: float = 1.0):
    """A stored per-step column as a curve (a step before any target point was seen has no
    Chamfer distance: NaN, a gap in the figure)."""
    return lambda row: [sign * v if np.isfinite(v) else float("nan") for v in row[column]] if row.get(column) else None


MEASURES = {m.name: m for m in (
    Measure("final", "final_reward", "final cumulative reward", _final, curve=_cumulative),
    # what next-best-view papers report as coverage AUC: it rewards gathering early
    Measure("auc", "coverage_auc", "coverage AUC (mean cumulative reward over steps 1..T)", _auc, curve=_cumulative),
    # the reward is coverage of what the pose graph can see; this is coverage of the whole target
    # surface (NaN for an episode stored before its world's visible share was kept)
    Measure("surface", "surface_coverage", "final coverage of the whole target surface", _surface,
            curve=_surface_curve),
    # reconstruction quality, as learned next-best-view work reports it (harness.sensing.reconstruction)
    Measure("fscore", "fscore", "F-score at one voxel of the observed target points against the surface",
            _stored("fscore"), curve=_stored_steps("fscore_steps")),
    # negated, so that higher is better as for every measure (a table's -0.020 is 2 cm)
    Measure("chamfer", "neg_chamfer", "negated Chamfer distance (m) of the observed target points to the surface",
            _stored("chamfer", -1.0), bounds=(-float("inf"), 0.0), curve=_stored_steps("chamfer_steps", -1.0)),
)}


def score(row: dict, measure: str = "final") -> float:
    """A stored episode's value under `measure` (a key of `MEASURES`)."""
    return MEASURES[measure].of(row)


def describe(measure: str) -> str:
    return MEASURES[measure].description
