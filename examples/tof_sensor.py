"""A sensor plug-in: a multizone time-of-flight sensor (an 8 x 8 grid of zones over a
45-degree square field of view, as small ranging sensors have), each zone one ray.

    cd examples && ../.venv/bin/python -m harness list --plugins tof_sensor

A sensor subclasses `harness.Sensor`: it sets its rays (`directions`, unit vectors in its
frame: x right, y up, looking along -z), `max_range` and `shape`; the ray casting (PyBullet
or Open3D, its `backend`) is the base class's."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from harness import Params, Sensor, register


class TofParams(Params):
    zones: int = Field(8, ge=1, le=64, description="zones per side")
    fov: float = Field(45.0, gt=0.0, lt=170.0, description="degrees, each side")
    max_range: float = Field(4.0, gt=0.0, le=100.0, description="metres")
    backend: Literal["pybullet", "open3d"] = "pybullet"


class MultizoneTof(Sensor):
    Params = TofParams
    dimension = 3

    def __init__(self, **params):
        self.params = TofParams(**params)
        p = self.params
        half = np.tan(np.radians(p.fov) / 2)
        centres = (np.arange(p.zones) + 0.5) / p.zones * 2 - 1  # zone centres in [-1, 1]
        x, y = np.meshgrid(centres * half, -centres * half)
        rays = np.stack([x.ravel(), y.ravel(), -np.ones(x.size)], -1)
        self.directions = rays / np.linalg.norm(rays, axis=1, keepdims=True)
        self.max_range = p.max_range
        self.shape = (p.zones, p.zones)


register("sensor", "multizone_tof", "tof_sensor:MultizoneTof", "an 8 x 8 multizone time-of-flight sensor")
