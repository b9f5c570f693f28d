"""Small helpers shared by the built-in generators."""

from __future__ import annotations

import numpy as np

TARGET_COLOURS = [(0.90, 0.45, 0.20, 1), (0.20, 0.55, 0.85, 1), (0.35, 0.75, 0.35, 1),
                  (0.85, 0.25, 0.45, 1), (0.95, 0.80, 0.25, 1), (0.55, 0.40, 0.80, 1)]
CLUTTER_COLOUR = (0.55, 0.55, 0.55, 1)
SUPPORT_COLOUR = (0.55, 0.42, 0.30, 1)


def colour(rng: np.random.Generator):
    return TARGET_COLOURS[int(rng.integers(len(TARGET_COLOURS)))]


def footprint_radius(shape: str, size) -> float:
    """Radius of a circle that contains the body's footprint."""
    if shape == "box":
        return float(np.hypot(size[0], size[1]) / 2)
    return float(size[0])


def place_without_overlap(rng, radius, lo, hi, placed, gap=0.02, tries=200, accept=None):
    """A centre (x, y) in [lo, hi] whose circle of `radius` clears `placed` [(x, y, r)]."""
    for _ in range(tries):
        x, y = rng.uniform(lo[0] + radius, hi[0] - radius), rng.uniform(lo[1] + radius, hi[1] - radius)
        if accept is not None and not accept(x, y):
            continue
        if all(np.hypot(x - px, y - py) > radius + pr + gap for px, py, pr in placed):
            return x, y
    return None
