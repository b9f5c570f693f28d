"""Sensors `H(v, phi)`. A sensor is a fixed bundle of rays in its own frame (unit
directions, OpenGL camera convention: x right, y up, looking along -z); a measurement
is, per ray, the range to the first surface (metres, `max_range` where nothing was hit)
and the PyBullet id of the body hit (-1 for none)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, Field, model_validator

from ..contracts.params import Params
from ..contracts.scene import open3d_module
from .bullet import BulletScene, pybullet

MAX_RAYS_PER_BATCH = 16_383  # rayTestBatch limit (docs/design.md, "Renderer facts")
Backend = Literal["pybullet", "open3d"]


class Open3DScene:
    """A scene's bodies in an Open3D `RaycastingScene` (Embree); `cast` maps hits back to
    body indices."""

    def __init__(self, scene):
        o3d = open3d_module()

        self._o3d = o3d
        self.raycaster = o3d.t.geometry.RaycastingScene()
        geometry_ids = []
        for body in scene.bodies:
            mesh = body.mesh()
            geometry_ids.append(int(self.raycaster.add_triangles(
                o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))))
        self.body_of_geometry = np.full(max(geometry_ids, default=-1) + 2, -1, np.int64)
        self.body_of_geometry[geometry_ids] = np.arange(len(geometry_ids))

    def cast(self, origins: np.ndarray, directions: np.ndarray):
        """Distance along each unit ray to the first surface (inf: none) and the index of the
        body hit (-1: none), all rays in one call."""
        rays = np.empty((len(origins), 6), np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = directions
        return self.cast_rays(rays)

    def cast_rays(self, rays: np.ndarray):
        """`cast` for a prepared (m, 6) float32 array of origins and unit directions."""
        answer = self.raycaster.cast_rays(self._o3d.core.Tensor(rays))
        distance = answer["t_hit"].numpy()
        geometry = answer["geometry_ids"].numpy()
        hit = np.isfinite(distance)
        lookup = self.body_of_geometry
        body = np.full(len(distance), -1, np.int32)
        body[hit] = lookup[np.minimum(geometry[hit].astype(np.int64), len(lookup) - 1)]
        return distance, body

    def close(self) -> None:
        self.raycaster = None


def prepare_scene(scene, backend: str):
    """The scene loaded for a backend: a PyBullet DIRECT client or an Open3D ray caster."""
    return Open3DScene(scene) if backend == "open3d" else BulletScene(scene)


def rays_float32(directions, positions, rotations) -> np.ndarray:
    """(n * R, 6) float32 rays (origin, unit direction) of R sensor-frame rays at n poses,
    filled node by node (no large float64 temporaries)."""
    n, r = len(positions), len(directions)
    rays = np.empty((n, r, 6), np.float32)
    directions32 = np.asarray(directions, np.float32)
    for k in range(n):
        rays[k, :, :3] = positions[k]
        np.matmul(directions32, np.asarray(rotations[k], np.float32).T, out=rays[k, :, 3:])
    return rays.reshape(-1, 6)


def _world_rays(directions, positions, rotations):
    """Origins and unit directions (n * R, 3) of R sensor-frame rays at n poses."""
    world = np.matmul(directions[None, :, :], np.transpose(np.asarray(rotations, float), (0, 2, 1)))
    origins = np.broadcast_to(np.asarray(positions, float)[:, None, :], world.shape)
    return origins.reshape(-1, 3), world.reshape(-1, 3)


class Sensor:
    """A fixed bundle of rays (`directions`, (R, 3) unit, sensor frame) rendered on a scene
    prepared for the sensor's backend. A plug-in sensor sets `Params` (with a `backend`
    field), `dimension`, and in `__init__` its `params`, `directions`, `max_range` and
    `shape` (a measurement's image shape, whose product is R; ranges are (n, R)); the ray
    casting is `cast_rays`'s unless it overrides `render_prepared`."""

    params: BaseModel
    directions: np.ndarray
    max_range: float
    shape: tuple

    @property
    def n_rays(self) -> int:
        """R, the rays of one measurement."""
        return len(self.directions)

    def render(self, scene, positions, rotations):
        """Ranges (n, R) float32 (max range: no return) and the index of the body hit
        (n, R) int32 (-1: none) for n poses of the `Scene`."""
        prepared = prepare_scene(scene, self.params.backend)
        try:
            return self.render_prepared(prepared, positions, rotations)
        finally:
            prepared.close()

    def render_prepared(self, prepared, positions, rotations):
        """`render` on a scene already loaded by `prepare_scene` for this backend: by
        default every ray cast to `max_range` (`cast_rays`)."""
        return self.cast_rays(prepared, positions, rotations)

    def cast_rays(self, prepared, positions, rotations):
        """Ranges and bodies hit of the sensor's rays at n poses, each cast to the first
        surface within `max_range` (PyBullet's `rayTestBatch` or Open3D's ray casting)."""
        starts, directions = _world_rays(self.directions, positions, rotations)
        shape = (len(positions), self.n_rays)
        if self.params.backend == "open3d":
            distance, body = prepared.cast(starts, directions)
            hit = (body >= 0) & (distance <= self.max_range)
        else:
            fractions, ids = ray_test(prepared.client, starts, starts + directions * self.max_range)
            body = prepared.body_index(ids)
            hit = body >= 0
            distance = fractions * self.max_range
        ranges = np.where(hit, distance, self.max_range)
        return ranges.reshape(shape).astype(np.float32), np.where(hit, body, -1).reshape(shape).astype(np.int32)


class DepthCameraParams(Params):
    width: int = Field(160, ge=4, le=1280)
    height: int = Field(120, ge=4, le=960)
    fov: float = Field(60.0, gt=1.0, lt=170.0, description="vertical field of view, degrees")
    near: float = Field(0.05, gt=0.0)
    far: float = Field(4.0, gt=0.0, le=1000.0)
    backend: Backend = Field("pybullet", description="pybullet (TinyRenderer) or open3d (ray casting)")

    @model_validator(mode="after")
    def _clipping(self):
        if self.near >= self.far:
            raise ValueError(f"near ({self.near}) must be less than far ({self.far})")
        return self


class DepthCamera(Sensor):
    """Pinhole depth camera rendered with PyBullet's TinyRenderer. Depth comes back as an
    OpenGL z-buffer; it is linearised to metric depth along the camera axis and turned
    into range along each pixel's ray."""

    Params = DepthCameraParams
    dimension = 3

    def __init__(self, **params):
        self.params = DepthCameraParams(**params)
        p = self.params
        self.max_range = p.far
        self.shape = (p.height, p.width)
        tan_v = np.tan(np.radians(p.fov) / 2)
        tan_h = tan_v * p.width / p.height
        cols, rows = np.meshgrid(np.arange(p.width), np.arange(p.height))
        # TinyRenderer samples pixel (row i, col j) at NDC x = 2j/w - 1, y = 1 - 2(i+1)/h,
        # not at the pixel centre (docs/design.md, "Renderer facts"); centres give ~1 cm errors at 2 m.
        ndc_x = 2.0 * cols / p.width - 1.0
        ndc_y = 1.0 - 2.0 * (rows + 1) / p.height
        axis_dirs = np.stack([ndc_x * tan_h, ndc_y * tan_v, -np.ones_like(ndc_x)], -1).reshape(-1, 3)
        self._axis_norm = np.linalg.norm(axis_dirs, axis=1)  # range = depth * norm
        self.directions = axis_dirs / self._axis_norm[:, None]
        self._projection = None

    def view_matrix(self, position, rotation) -> list[float]:
        """Column-major world-to-camera matrix for PyBullet."""
        world_to_camera = np.eye(4)
        world_to_camera[:3, :3] = rotation.T
        world_to_camera[:3, 3] = -rotation.T @ position
        return world_to_camera.reshape(-1, order="F").tolist()

    def render_prepared(self, prepared, positions, rotations):
        if self.params.backend == "open3d":
            return self._render_open3d(prepared, positions, rotations)
        return self._render_pybullet(prepared, positions, rotations)

    def _render_pybullet(self, bullet_scene, positions, rotations):
        p = pybullet()
        prm = self.params
        client = bullet_scene.client
        if self._projection is None:
            self._projection = client.computeProjectionMatrixFOV(prm.fov, prm.width / prm.height, prm.near, prm.far)
        body_index = bullet_scene.body_index
        ranges = np.empty((len(positions), self.n_rays), np.float32)
        hits = np.empty((len(positions), self.n_rays), np.int32)
        for k, (position, rotation) in enumerate(zip(positions, rotations)):
            _, _, _, zbuffer, segmentation = client.getCameraImage(
                prm.width, prm.height, self.view_matrix(position, rotation), self._projection,
                renderer=p.ER_TINY_RENDERER,
            )
            zbuffer = np.asarray(zbuffer, np.float64).reshape(-1)
            segmentation = np.asarray(segmentation, np.int64).reshape(-1)
            depth = prm.far * prm.near / (prm.far - (prm.far - prm.near) * zbuffer)
            hit = (segmentation >= 0) & (zbuffer < 1.0)
            ranges[k] = np.where(hit, depth * self._axis_norm, self.max_range)
            hits[k] = np.where(hit, body_index(segmentation & ((1 << 24) - 1)), -1)
        return ranges, hits

    def _render_open3d(self, raycaster, positions, rotations):
        prm = self.params
        shape = (len(positions), self.n_rays)
        distance, body = raycaster.cast_rays(rays_float32(self.directions, positions, rotations))
        distance, body = distance.reshape(shape), body.reshape(shape)
        depth = distance / self._axis_norm.astype(np.float32)
        hit = (body >= 0) & (depth >= prm.near) & (depth < prm.far)  # the camera's clipping planes
        ranges = np.where(hit, distance, np.float32(self.max_range))
        body[~hit] = -1
        return ranges, body

    def depth_image(self, ranges: np.ndarray) -> np.ndarray:
        """Metric depth along the camera axis (h, w) from one node's ranges."""
        return (ranges / self._axis_norm).reshape(self.shape)


class PlanarLaserParams(Params):
    n_rays: int = Field(181, ge=2, le=100_000)
    fov: float = Field(180.0, gt=0.0, le=360.0, description="degrees")
    max_range: float = Field(6.0, gt=0.0, le=1000.0)
    backend: Backend = Field("pybullet", description="pybullet (rayTestBatch) or open3d (ray casting)")


class PlanarLaser(Sensor):
    """A 2D laser scanner in the sensor's x/-z plane (horizontal for an upright pose),
    rendered with `rayTestBatch` in chunks of at most 16,383 rays."""

    Params = PlanarLaserParams
    dimension = 2

    def __init__(self, **params):
        self.params = PlanarLaserParams(**params)
        p = self.params
        self.max_range = p.max_range
        self.shape = (p.n_rays,)
        full_circle = p.fov >= 360.0
        half = np.radians(p.fov) / 2
        angles = np.linspace(-half, half, p.n_rays, endpoint=not full_circle)
        self.directions = np.stack([np.sin(angles), np.zeros_like(angles), -np.cos(angles)], -1)


def ray_test(client, starts: np.ndarray, ends: np.ndarray):
    """Hit fraction (m,) and hit body id (m,) for segments `starts -> ends`, batched. The
    arrays go to PyBullet as they are (float64, C order): its numpy path reads them 3x
    faster than it reads the same points as lists, with the same results."""
    fractions = np.ones(len(starts))
    ids = np.full(len(starts), -1, np.int64)
    starts = np.ascontiguousarray(starts, dtype=np.float64)
    ends = np.ascontiguousarray(ends, dtype=np.float64)
    for lo in range(0, len(starts), MAX_RAYS_PER_BATCH):
        hi = min(lo + MAX_RAYS_PER_BATCH, len(starts))
        results = client.rayTestBatch(starts[lo:hi], ends[lo:hi])
        ids[lo:hi] = [r[0] for r in results]
        fractions[lo:hi] = [r[2] for r in results]
    return fractions, ids
