"""Surface voxelization, compiled: the voxels that contain points of a triangle mesh's
surface, sampled exactly as `voxels.surface_points` samples them (trimesh's
`subdivide_to_size`, then each small face's centroid and three near-corner points, moved
`inset` inside along the face normal), without building the subdivided mesh.

A face's subdivision depends only on its own edges (an edge is bisected when longer than
`max_edge`, its midpoint shared with the neighbour, which bisects it too), so each input
face is refined on its own, with the same templates, in the same vertex order and the same
floating-point operations as trimesh: the voxel set is identical."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..compiled import threaded

MAX_LEVELS = 30  # as `surface_points`' max_iter


@njit(cache=True)
def _length(a, b):
    d0, d1, d2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@njit(cache=True)
def _squared(a, b):
    d0, d1, d2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return d0 * d0 + d1 * d1 + d2 * d2


@njit(cache=True)
def _mark(p0, p1, p2, lo, size, shape, mask):
    i = int(np.floor((p0 - lo[0]) / size))
    j = int(np.floor((p1 - lo[1]) / size))
    k = int(np.floor((p2 - lo[2]) / size))
    if 0 <= i < shape[0] and 0 <= j < shape[1] and 0 <= k < shape[2]:
        mask[(i * shape[1] + j) * shape[2] + k] = True


@njit(cache=True)
def _emit(t, inset, lo, size, shape, mask):
    """Mark the voxels of the face's four sample points."""
    c0 = (t[0, 0] + t[1, 0] + t[2, 0]) / 3
    c1 = (t[0, 1] + t[1, 1] + t[2, 1]) / 3
    c2 = (t[0, 2] + t[1, 2] + t[2, 2]) / 3
    u0, u1, u2 = t[1, 0] - t[0, 0], t[1, 1] - t[0, 1], t[1, 2] - t[0, 2]
    v0, v1, v2 = t[2, 0] - t[0, 0], t[2, 1] - t[0, 1], t[2, 2] - t[0, 2]
    n0 = u1 * v2 - u2 * v1
    n1 = u2 * v0 - u0 * v2
    n2 = u0 * v1 - u1 * v0
    norm = max(np.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-300)
    n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
    _mark(c0 - inset * n0, c1 - inset * n1, c2 - inset * n2, lo, size, shape, mask)
    for s in range(3):
        _mark((c0 + 0.98 * (t[s, 0] - c0)) - inset * n0, (c1 + 0.98 * (t[s, 1] - c1)) - inset * n1,
              (c2 + 0.98 * (t[s, 2] - c2)) - inset * n2, lo, size, shape, mask)


@njit(cache=True, nogil=True)
def _put(stack, row, a, b, c):
    """stack[row] = (a, b, c): one compiled copy, not one per template (compile time)."""
    for k in range(3):
        stack[row, 0, k] = a[k]
        stack[row, 1, k] = b[k]
        stack[row, 2, k] = c[k]


@threaded(cache=True, nogil=True)
def surface_mask(vertices, faces, max_edge, inset, lo, size, shape, mask):
    """Set `mask` (flat, grid size) at the voxels of the mesh's surface samples (faces in
    parallel: they only ever set True). Returns False if some face needs more than
    `MAX_LEVELS` levels (trimesh's max_iter error)."""
    too_deep = 0
    for f in prange(faces.shape[0]):
        # np.int64: the parallel loop's index is unsigned, the sequential typing's signed, and
        # each would compile a specialisation of its own
        too_deep += _refine_face(vertices, faces, np.int64(f), max_edge, inset, lo, size, shape, mask)
    return too_deep == 0


@njit(cache=True, nogil=True)
def _refine_face(vertices, faces, f, max_edge, inset, lo, size, shape, mask):
    """Refine face f and mark its samples; 1 if it needs more than `MAX_LEVELS` levels."""
    stack = np.empty((3 * MAX_LEVELS + 8, 3, 3))
    depth = np.empty(3 * MAX_LEVELS + 8, np.int64)
    t = np.empty((3, 3))
    mid = np.empty((3, 3))
    split = np.empty(3, np.bool_)
    # element by element, here and below: a slice assignment compiles numba's shape-mismatch
    # message (string formatting), seconds of compiling for nothing
    for k in range(3):
        for x in range(3):
            stack[0, k, x] = vertices[faces[f, k], x]
    depth[0] = 0
    top = 1
    while top > 0:
        top -= 1
        for k in range(3):
            for x in range(3):
                t[k, x] = stack[top, k, x]
        level = depth[top]
        count = 0
        for e in range(3):
            a, b = t[e], t[(e + 1) % 3]
            split[e] = _length(a, b) > max_edge
            if split[e]:
                count += 1
                for k in range(3):
                    mid[e, k] = (a[k] + b[k]) / 2
        if count == 0:
            _emit(t, inset, lo, size, shape, mask)
            continue
        if level >= MAX_LEVELS:
            return 1
        first = top
        if count == 1:
            j = 0
            while not split[j]:
                j += 1
            a, b, c, p = t[j], t[(j + 1) % 3], t[(j + 2) % 3], mid[j]
            _put(stack, top, a, p, c)
            _put(stack, top + 1, p, b, c)
            top += 2
        elif count == 2:
            u = 0
            while split[u]:
                u += 1
            j = (u + 1) % 3
            a, b, c = t[j], t[(j + 1) % 3], t[(j + 2) % 3]
            p, q = mid[j], mid[(j + 1) % 3]
            _put(stack, top, p, b, q)
            if _squared(a, q) <= _squared(p, c):
                _put(stack, top + 1, a, p, q)
                _put(stack, top + 2, a, q, c)
            else:
                _put(stack, top + 1, a, p, c)
                _put(stack, top + 2, p, q, c)
            top += 3
        else:
            _put(stack, top, t[0], mid[0], mid[2])
            _put(stack, top + 1, mid[0], t[1], mid[1])
            _put(stack, top + 2, mid[2], mid[1], t[2])
            _put(stack, top + 3, mid[0], mid[1], mid[2])
            top += 4
        for row in range(first, top):
            depth[row] = level + 1
    return 0
