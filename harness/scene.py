"""A world `phi`: rigid bodies with poses inside an axis-aligned workspace, available as
trimesh meshes (for voxelization and previews) and as a PyBullet DIRECT client (for
rendering, `harness.sensing.bullet.BulletScene`). Both are built from the same triangle
meshes, so they agree exactly."""

from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import asdict, dataclass, field, replace

import numpy as np


@dataclass(frozen=True)
class Body:
    """One rigid body. `size` is (x, y, z) extents for a box, (radius, height) for an
    upright cylinder, (radius,) for a sphere; `position` is the body centre in metres,
    `yaw` its rotation about z in radians."""

    shape: str
    size: tuple[float, ...]
    position: tuple[float, float, float]
    yaw: float = 0.0
    role: str = "clutter"
    color: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)

    @property
    def is_target(self) -> bool:
        return self.role == "target"

    def mesh(self):
        """The body as a `trimesh.Trimesh` in world coordinates (cached: do not modify it)."""
        return _body_mesh(self)

    def _build_mesh(self):
        import trimesh

        if self.shape == "box":
            mesh = trimesh.creation.box(extents=self.size)
        elif self.shape == "cylinder":
            mesh = trimesh.creation.cylinder(radius=self.size[0], height=self.size[1], sections=24)
        elif self.shape == "sphere":
            mesh = trimesh.creation.icosphere(subdivisions=2, radius=self.size[0])
        else:
            raise ValueError(f"unknown shape {self.shape!r}")
        transform = trimesh.transformations.rotation_matrix(self.yaw, [0, 0, 1])
        transform[:3, 3] = self.position
        mesh.apply_transform(transform)
        return mesh

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(m,) bool: points (m, 3) inside the body grown by `margin` metres."""
        local = np.asarray(points, float) - np.asarray(self.position)
        c, s = np.cos(-self.yaw), np.sin(-self.yaw)
        x, y = c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]
        z = local[:, 2]
        if self.shape == "box":
            hx, hy, hz = (np.asarray(self.size) / 2) + margin
            return (np.abs(x) <= hx) & (np.abs(y) <= hy) & (np.abs(z) <= hz)
        if self.shape == "cylinder":
            return (np.hypot(x, y) <= self.size[0] + margin) & (np.abs(z) <= self.size[1] / 2 + margin)
        return np.sqrt(x * x + y * y + z * z) <= self.size[0] + margin

    def footprint_prism(self, height: float) -> "Body":
        """The body extruded in z from the ground to `height` (for 2D worlds)."""
        if self.shape == "box":
            size = (self.size[0], self.size[1], height)
            shape = "box"
        else:
            size = (self.size[0], height)
            shape = "cylinder"
        position = (self.position[0], self.position[1], height / 2)
        return replace(self, shape=shape, size=size, position=position)


@functools.lru_cache(maxsize=4096)
def _body_mesh(body: Body):
    return body._build_mesh()


@dataclass(frozen=True)
class Scene:
    """Bodies plus the workspace box `[lo, hi]` (metres) that the voxel grid covers.
    In 2D (`dimension == 2`) every body is a vertical prism and the sensor plane is at
    `plane_height`."""

    bodies: tuple[Body, ...]
    workspace_lo: tuple[float, float, float]
    workspace_hi: tuple[float, float, float]
    dimension: int = 3
    plane_height: float = 0.5
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def targets(self) -> list[Body]:
        return [b for b in self.bodies if b.is_target]

    @property
    def centre(self) -> np.ndarray:
        return (np.asarray(self.workspace_lo) + np.asarray(self.workspace_hi)) / 2

    def to_2d(self, wall_height: float = 1.0, plane_height: float = 0.5) -> "Scene":
        """The 2D version: supports dropped, everything else extruded to prisms."""
        bodies = tuple(b.footprint_prism(wall_height) for b in self.bodies if b.role != "support")
        lo = (self.workspace_lo[0], self.workspace_lo[1], 0.0)
        hi = (self.workspace_hi[0], self.workspace_hi[1], wall_height)
        return Scene(bodies, lo, hi, dimension=2, plane_height=plane_height, meta=self.meta)

    def to_json(self) -> dict:
        return {
            "bodies": [asdict(b) for b in self.bodies],
            "workspace_lo": list(self.workspace_lo),
            "workspace_hi": list(self.workspace_hi),
            "dimension": self.dimension,
            "plane_height": self.plane_height,
        }

    def fingerprint(self) -> str:
        """A stable hash of the geometry (same scene, same fingerprint, in any process)."""
        text = json.dumps(self.to_json(), sort_keys=True, default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def inside_any(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(m,) bool: points inside some body (grown by `margin`)."""
        inside = np.zeros(len(points), bool)
        for body in self.bodies:
            inside |= body.contains(points, margin)
        return inside

    def meshes(self) -> list:
        return [b.mesh() for b in self.bodies]
