"""Belief: all that a non-clairvoyant policy knows of the world. The occupancy grid
updated from measurements, the compiled information-gain kernels, and the feature
matrix of the learners.

May import: the core and `harness.sensing`. Never running or reporting."""

from .kernels import METRICS
from .occupancy import OccupancyBelief, belief_factory, entropy, logit, subsample_directions

__all__ = ["METRICS", "OccupancyBelief", "belief_factory", "entropy", "logit", "subsample_directions"]
