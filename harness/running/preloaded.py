"""Imported once by the fork server a local pool's workers are forked from
(`workers.pool_context`): the third-party libraries every worker imports for its first
tasks (numba for the kernels, trimesh and PyBullet for rendering, matplotlib for the
report's figures), so that each worker starts with them in memory instead of importing
them itself (`bench/runcost.py` measures what a run saves). Libraries only: the server keeps no module of
the harness but this one and its packages, so the harness and the plug-ins are imported
in each worker from their files as they are when it starts, as a spawned worker would."""

import sys

import matplotlib
import matplotlib.pyplot  # noqa: F401  (its backend is chosen where the first figure is drawn)
import numba  # noqa: F401
import numpy  # noqa: F401
import pydantic  # noqa: F401
import scipy.spatial  # noqa: F401
import trimesh  # noqa: F401
import yaml  # noqa: F401

from ..sensing.bullet import pybullet

pybullet()  # imported without its banner, which would go to the run's terminal
for _name in ("harness.sensing.bullet", "harness.sensing"):
    sys.modules.pop(_name, None)  # re-imported by each worker, from its file
