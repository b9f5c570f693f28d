"""The voxel grid over the workspace, surface voxelization of target bodies, and covered
sets as packed `uint64` bitsets (bit k = k-th surface voxel in sorted order)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Grid:
    """An axis-aligned grid: voxel (i, j, k) spans `lo + [i, i+1) * voxel_size` etc.
    Linear index = (i * ny + j) * nz + k."""

    lo: tuple[float, float, float]
    voxel_size: float
    shape: tuple[int, int, int]

    @classmethod
    def for_scene(cls, scene, voxel_size: float) -> "Grid":
        lo = np.asarray(scene.workspace_lo, float)
        hi = np.asarray(scene.workspace_hi, float)
        if scene.dimension == 2:  # one z layer centred on the sensor plane
            lo[2] = scene.plane_height - voxel_size / 2
            hi[2] = scene.plane_height + voxel_size / 2
        shape = tuple(int(max(1, np.ceil((hi[i] - lo[i]) / voxel_size - 1e-9))) for i in range(3))
        return cls(tuple(float(x) for x in lo), float(voxel_size), shape)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def index(self, points: np.ndarray) -> np.ndarray:
        """Linear voxel index of each point (m, 3); -1 outside the grid."""
        ijk = np.floor((points - np.asarray(self.lo)) / self.voxel_size).astype(np.int64)
        shape = np.asarray(self.shape)
        inside = np.all((ijk >= 0) & (ijk < shape), axis=1)
        linear = (ijk[:, 0] * shape[1] + ijk[:, 1]) * shape[2] + ijk[:, 2]
        return np.where(inside, linear, -1)

    def centres(self, linear: np.ndarray) -> np.ndarray:
        """Centres (m, 3) of voxels given by linear index."""
        ny, nz = self.shape[1], self.shape[2]
        ijk = np.stack([linear // (ny * nz), (linear // nz) % ny, linear % nz], -1)
        return np.asarray(self.lo) + (ijk + 0.5) * self.voxel_size


SURFACE_INSET = 1e-4  # metres: surface points and ray hits are taken this far inside the body


def surface_points(mesh, spacing: float, inset: float = SURFACE_INSET) -> np.ndarray:
    """Deterministic points just inside a mesh surface (`inset` along the inward normal),
    no two neighbours further apart than `spacing`. The inset makes a face that lies
    exactly on a voxel boundary belong to the voxel inside the body, consistently with
    ray hits (`hit_points_inset`)."""
    import trimesh

    vertices, faces = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=spacing, max_iter=30)
    corners = vertices[faces]                       # (F, 3, 3)
    centroids = corners.mean(axis=1)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    near_corners = centroids[:, None, :] + 0.98 * (corners - centroids[:, None, :])
    points = np.concatenate([centroids[:, None, :], near_corners], axis=1) - inset * normals[:, None, :]
    return points.reshape(-1, 3)


def hit_points_inset(origin: np.ndarray, directions: np.ndarray, ranges: np.ndarray,
                     inset: float = SURFACE_INSET) -> np.ndarray:
    """World points of ray hits moved `inset` further along the ray, into the body hit."""
    return origin + directions * (ranges[:, None] + inset)


def surface_voxels(target_meshes, grid: Grid) -> np.ndarray:
    """Sorted unique linear indices of the voxels that contain target surface points (the
    points of `surface_points`, voxelized by the compiled `surface.surface_mask`)."""
    from .surface import surface_mask

    mask = np.zeros(grid.size, np.bool_)
    lo, shape = np.asarray(grid.lo, float), np.asarray(grid.shape, np.int64)
    hi = lo + shape * grid.voxel_size
    for mesh in target_meshes:
        vertices, faces = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
        corners = vertices[faces]  # only faces whose box meets the grid's can mark a voxel
        meets = np.all((corners.min(axis=1) <= hi + grid.voxel_size) & (corners.max(axis=1) >= lo - grid.voxel_size), axis=1)
        if not meets.all():
            faces = faces[meets]
        if not len(faces):
            continue
        if not surface_mask(vertices, faces,
                            grid.voxel_size / 3, SURFACE_INSET, lo, grid.voxel_size, shape, mask):
            raise ValueError("a target mesh needs more than 30 levels of subdivision at this voxel size")
    return np.flatnonzero(mask)


def surface_voxels_reference(target_meshes, grid: Grid) -> np.ndarray:
    """`surface_voxels` with trimesh's subdivision and numpy (slow): the definition it is tested against."""
    if not target_meshes:
        return np.zeros(0, np.int64)
    points = np.concatenate([surface_points(m, grid.voxel_size / 3) for m in target_meshes])
    linear = grid.index(points)
    return np.unique(linear[linear >= 0])


def n_words(n_bits: int) -> int:
    return max(1, (n_bits + 63) // 64)


def pack_bits(mask: np.ndarray) -> np.ndarray:
    """(n, bits) bool -> (n, words) uint64 (little bit order)."""
    mask = np.atleast_2d(mask)
    words = n_words(mask.shape[1])
    padded = np.zeros((mask.shape[0], words * 64), bool)
    padded[:, : mask.shape[1]] = mask
    return np.packbits(padded, axis=1, bitorder="little").view(np.uint64)


def unpack_bits(bits: np.ndarray, n_bits: int) -> np.ndarray:
    """(n, words) uint64 -> (n, n_bits) bool."""
    bits = np.atleast_2d(bits)
    return np.unpackbits(bits.view(np.uint8), axis=1, bitorder="little")[:, :n_bits].astype(bool)


def popcount(bits: np.ndarray) -> np.ndarray:
    """Number of set bits along the last axis."""
    return np.bitwise_count(bits).sum(axis=-1, dtype=np.int64)


def marginal_gains(node_bits: np.ndarray, covered: np.ndarray) -> np.ndarray:
    """|C_v minus covered| for every node v: (n, words), (words,) -> (n,)."""
    return popcount(node_bits & ~covered)
