"""A world `phi`: rigid bodies with poses inside an axis-aligned workspace, available as
trimesh meshes (for voxelization and previews) and as a PyBullet DIRECT client (for
rendering, `harness.sensing.bullet.BulletScene`). Both are built from the same triangle
meshes, so they agree exactly. A body is a primitive (box, cylinder, sphere) or a triangle
mesh read from a file (`shape="mesh"`, see `Body.mesh_file`)."""

from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

PYBULLET_DATA = "pybullet_data:"  # mesh_file prefix: a file shipped with pybullet_data
MESH_UP_AXES = ("z", "y", "x")


def mesh_path(mesh_file: str) -> Path:
    """The file a `Body.mesh_file` names ("pybullet_data:duck.obj" or a path)."""
    if mesh_file.startswith(PYBULLET_DATA):
        import pybullet_data

        return Path(pybullet_data.getDataPath()) / mesh_file[len(PYBULLET_DATA):]
    return Path(mesh_file)


@functools.lru_cache(maxsize=64)
def _load_raw(mesh_file: str, up: str, mtime: float):
    """The mesh of a file, z up, centred on its bounding box (cached per file version)."""
    from .meshes import load_mesh

    mesh = load_mesh(mesh_path(mesh_file))
    if up != "z":
        import trimesh

        # y up -> z up: +90 degrees about x; x up -> z up: -90 degrees about y
        axis, angle = ([1, 0, 0], np.pi / 2) if up == "y" else ([0, 1, 0], -np.pi / 2)
        mesh.apply_transform(trimesh.transformations.rotation_matrix(angle, axis))
    lo, hi = mesh.bounds
    mesh.apply_translation(-(lo + hi) / 2)
    return mesh


def mesh_extents(mesh_file: str, up: str = "z") -> np.ndarray:
    """(x, y, z) extents of a mesh file's bounding box once turned z up (file units)."""
    return np.asarray(raw_mesh(mesh_file, up).extents, float)


def raw_mesh(mesh_file: str, up: str = "z"):
    """A mesh file as a trimesh, turned z up, in file units (cached while the file is
    unchanged): what `mesh_extents` measures and a `Body` of it is scaled from."""
    path = mesh_path(mesh_file)
    try:
        mtime = os.stat(path).st_mtime
    except OSError:
        mtime = -1.0
    return _load_raw(mesh_file, up, mtime)


@dataclass(frozen=True)
class Body:
    """One rigid body. `size` is (x, y, z) extents for a box, (radius, height) for an
    upright cylinder, (radius,) for a sphere; `position` is the body centre in metres,
    `yaw` its rotation about z in radians.

    A mesh body (`shape="mesh"`) is the triangle mesh of `mesh_file` (a path, or
    "pybullet_data:<file>"), turned so that its axis `mesh_up` points up, scaled uniformly
    so that its bounding box is `size` (x, y, z) (give the file's proportions; the largest
    axis sets the scale), centred on `position`. For pose clearance and 2D footprints its
    bounding box stands in for it (`contains`)."""

    shape: str
    size: tuple[float, ...]
    position: tuple[float, float, float]
    yaw: float = 0.0
    role: str = "clutter"
    color: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    mesh_file: str = ""
    mesh_up: str = "z"

    def to_json(self) -> dict:
        """The body's fields; a primitive's omit the (empty) mesh fields, so scenes made of
        primitives keep the fingerprint they had before mesh bodies existed."""
        data = asdict(self)
        if self.shape != "mesh":
            data.pop("mesh_file")
            data.pop("mesh_up")
        return data

    @property
    def is_target(self) -> bool:
        """Whether the body is part of the target (whose surface the reward counts)."""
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
        elif self.shape == "mesh":
            raw = raw_mesh(self.mesh_file, self.mesh_up)
            scale = float(max(self.size)) / max(float(raw.extents.max()), 1e-12)
            mesh = raw.copy()
            mesh.apply_scale(scale)
        else:
            raise ValueError(f"unknown shape {self.shape!r}")
        transform = trimesh.transformations.rotation_matrix(self.yaw, [0, 0, 1])
        transform[:3, 3] = self.position
        mesh.apply_transform(transform)
        return mesh

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(m,) bool: points (m, 3) inside the body grown by `margin` metres. For a mesh:
        within `margin` of its surface, or inside it by the parity of ray crossings (for a
        mesh that is not watertight, the majority of 9 rays: a closed pillar of an open
        building is inside, its courtyards are not)."""
        if self.shape == "mesh":
            return _mesh_contains(self, np.asarray(points, float), margin)
        local = np.asarray(points, float) - np.asarray(self.position)
        c, s = np.cos(-self.yaw), np.sin(-self.yaw)
        x, y = c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]
        z = local[:, 2]
        if self.shape in ("box", "mesh"):
            hx, hy, hz = (np.asarray(self.size) / 2) + margin
            return (np.abs(x) <= hx) & (np.abs(y) <= hy) & (np.abs(z) <= hz)
        if self.shape == "cylinder":
            return (np.hypot(x, y) <= self.size[0] + margin) & (np.abs(z) <= self.size[1] / 2 + margin)
        return np.sqrt(x * x + y * y + z * z) <= self.size[0] + margin

    def footprint_prism(self, height: float) -> "Body":
        """The body extruded in z from the ground to `height` (for 2D worlds); a mesh body
        has no prism (`Scene.slice_2d` keeps meshes as they are)."""
        if self.shape == "mesh":
            raise ValueError("a mesh body has no footprint prism: use Scene.slice_2d")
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


@functools.lru_cache(maxsize=64)
def _distance_scene(body: Body):
    o3d = open3d_module()

    mesh = body.mesh()
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    return scene, bool(mesh.is_watertight)


def _mesh_contains(body: Body, points: np.ndarray, margin: float) -> np.ndarray:
    o3d = open3d_module()

    if len(points) == 0:
        return np.zeros(0, bool)
    scene, watertight = _distance_scene(body)
    query = o3d.core.Tensor(points.astype(np.float32))
    near = scene.compute_distance(query).numpy() <= margin
    # inside by the parity of ray crossings; an open mesh by a majority of 9 rays
    near |= scene.compute_occupancy(query, nsamples=1 if watertight else 9).numpy() > 0
    return near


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
        """The target bodies."""
        return [b for b in self.bodies if b.is_target]

    @property
    def centre(self) -> np.ndarray:
        """(3,) the workspace's centre in metres."""
        return (np.asarray(self.workspace_lo) + np.asarray(self.workspace_hi)) / 2

    def to_2d(self, wall_height: float = 1.0, plane_height: float = 0.5) -> "Scene":
        """The 2D version: supports dropped, everything else extruded to prisms."""
        bodies = tuple(b.footprint_prism(wall_height) for b in self.bodies if b.role != "support")
        lo = (self.workspace_lo[0], self.workspace_lo[1], 0.0)
        hi = (self.workspace_hi[0], self.workspace_hi[1], wall_height)
        return Scene(bodies, lo, hi, dimension=2, plane_height=plane_height, meta=self.meta)

    def slice_2d(self, plane_height: float) -> "Scene":
        """The 2D version of a scene that keeps its bodies (meshes) as they are: the planar
        sensor at `plane_height` sees their horizontal slice, and the one-layer grid holds
        the slice's surface voxels. Supports are kept (a mesh scene has no prisms to drop
        them from)."""
        return Scene(self.bodies, self.workspace_lo, self.workspace_hi, dimension=2,
                     plane_height=float(plane_height), meta=self.meta)

    def to_json(self) -> dict:
        """The scene as JSON data (what its fingerprint and the instance cache hold)."""
        return {
            "bodies": [b.to_json() for b in self.bodies],
            "workspace_lo": list(self.workspace_lo),
            "workspace_hi": list(self.workspace_hi),
            "dimension": self.dimension,
            "plane_height": self.plane_height,
            # a recorded world's camera path, for pictures (absent elsewhere: fingerprints unchanged)
            **({"trajectory": self.meta["trajectory"]} if "trajectory" in self.meta else {}),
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
        """Each body as a triangle mesh (trimesh), in body order."""
        return [b.mesh() for b in self.bodies]


MAX_BODIES = 20_000


class DegenerateWorld(ValueError):
    """A generated or recorded world on which no episode can mean anything (its unit fails
    with this message, naming the world)."""


def check_scene(scene: Scene, where: str) -> None:
    """Refuse a scene whose numbers are not finite, whose workspace is empty, or that has no
    target of positive size: every reward on it would be 0 or undefined."""
    lo, hi = np.asarray(scene.workspace_lo, float), np.asarray(scene.workspace_hi, float)
    if lo.shape != (3,) or hi.shape != (3,) or not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise DegenerateWorld(f"{where}: its workspace {tuple(lo)} .. {tuple(hi)} is not two finite 3D points")
    if not (hi > lo).all():
        raise DegenerateWorld(f"{where}: its workspace {tuple(lo)} .. {tuple(hi)} is empty (hi must exceed lo)")
    for index, body in enumerate(scene.bodies):
        numbers = np.asarray([*body.position, *body.size, body.yaw], float)
        if not np.isfinite(numbers).all():
            raise DegenerateWorld(f"{where}: body {index} ({body.shape}, {body.role}) has a position, size or yaw "
                                  f"that is not finite ({body.position}, {body.size}, {body.yaw})")
        if not (np.asarray(body.size, float) > 0).all():
            raise DegenerateWorld(f"{where}: body {index} ({body.shape}, {body.role}) has a size that is not "
                                  f"positive {body.size}")
    if not scene.targets:
        raise DegenerateWorld(f"{where}: has no target body (nothing to gather information about)")
    if len(scene.bodies) > MAX_BODIES:  # rendering it would take minutes a node
        raise DegenerateWorld(f"{where}: has {len(scene.bodies):,} bodies (at most {MAX_BODIES:,})")


def open3d_module():
    """Open3D, imported with its log at the error level: its warnings (printed by its C++
    core on standard output) would otherwise mix into the harness's output."""
    import open3d as o3d

    if not getattr(open3d_module, "quiet", False):
        o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
        open3d_module.quiet = True
    return o3d
