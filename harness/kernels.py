"""Compiled hot loops (numba, `cache=True`) with plain array arguments: exact voxel ray
traversal (Amanatides-Woo), the occupancy update of one measurement, and the batch of
information-gain metrics for many candidate views.

Grid convention (as `harness.voxels.Grid`): voxel (i, j, k) spans `lo + [i, i+1) * size`
on each axis; linear index `(i * ny + j) * nz + k`."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

INF = np.inf
N_METRICS = 6
METRICS = ("average_entropy", "occlusion_aware", "unobserved_voxel", "unobserved_entropy",
           "rear_side_voxel", "rear_side_entropy")


@njit(cache=True, inline="always")
def _clip(o, d, length, lo, hi):
    """Entry and exit distance of the segment o + t d, t in [0, length], with [lo, hi]."""
    t0, t1 = 0.0, length
    for a in range(3):
        if d[a] != 0.0:
            ta = (lo[a] - o[a]) / d[a]
            tb = (hi[a] - o[a]) / d[a]
            if ta > tb:
                ta, tb = tb, ta
            t0 = max(t0, ta)
            t1 = min(t1, tb)
        elif o[a] < lo[a] or o[a] >= hi[a]:
            return 1.0, 0.0
    return t0, t1


@njit(cache=True)
def traverse(o, d, length, lo, size, shape, out):
    """Voxels crossed by the segment o + t d (d unit), t in [0, length], in order, written
    as (i, j, k) rows into `out` (m, 3); returns how many. Exact: every voxel whose
    interior the segment passes through; where it crosses an edge or corner exactly, it
    steps x first, then y, then z (so one voxel touched only at that edge is included)."""
    hi = np.empty(3)
    for a in range(3):
        hi[a] = lo[a] + shape[a] * size
    t0, t1 = _clip(o, d, length, lo, hi)
    if t0 > t1:
        return 0
    idx = np.empty(3, np.int64)
    step = np.empty(3, np.int64)
    tmax = np.empty(3)
    tdelta = np.empty(3)
    for a in range(3):
        i = int(np.floor((o[a] + d[a] * t0 - lo[a]) / size))
        i = min(max(i, 0), shape[a] - 1)
        idx[a] = i
        if d[a] > 0:
            step[a] = 1
            tmax[a] = (lo[a] + (i + 1) * size - o[a]) / d[a]
            tdelta[a] = size / d[a]
        elif d[a] < 0:
            step[a] = -1
            tmax[a] = (lo[a] + i * size - o[a]) / d[a]
            tdelta[a] = -size / d[a]
        else:
            step[a] = 0
            tmax[a] = INF
            tdelta[a] = INF
    n = 0
    while n < out.shape[0]:
        out[n, 0] = idx[0]
        out[n, 1] = idx[1]
        out[n, 2] = idx[2]
        n += 1
        a = 0
        if tmax[1] < tmax[a]:
            a = 1
        if tmax[2] < tmax[a]:
            a = 2
        if tmax[a] >= t1:
            break
        idx[a] += step[a]
        if idx[a] < 0 or idx[a] >= shape[a]:
            break
        tmax[a] += tdelta[a]
    return n


@njit(cache=True)
def integrate_scan(log_odds, known, scan_mark, touched_buf, origin, ends, hit, lo, size, shape,
                   l_hit, l_miss, l_min, l_max):
    """Update the log-odds grid from one scan, OctoMap style: the voxel of each hit end
    point is occupied, the voxels a ray crosses before its end voxel are free; each voxel
    is updated at most once per scan and occupied wins over free. `ends` (R, 3) world end
    points, `hit` (R,) bool. Returns the number of voxels updated."""
    ny, nz = shape[1], shape[2]
    n_touched = 0
    # occupied end voxels first (they take precedence)
    for r in range(ends.shape[0]):
        if not hit[r]:
            continue
        i = int(np.floor((ends[r, 0] - lo[0]) / size))
        j = int(np.floor((ends[r, 1] - lo[1]) / size))
        k = int(np.floor((ends[r, 2] - lo[2]) / size))
        if i < 0 or j < 0 or k < 0 or i >= shape[0] or j >= ny or k >= nz:
            continue
        c = (i * ny + j) * nz + k
        if scan_mark[c] == 0:
            touched_buf[n_touched] = c
            n_touched += 1
        scan_mark[c] = 2
    cells = np.empty((shape[0] + ny + nz + 3, 3), np.int64)
    d = np.empty(3)
    for r in range(ends.shape[0]):
        length = 0.0
        for a in range(3):
            d[a] = ends[r, a] - origin[a]
            length += d[a] * d[a]
        length = np.sqrt(length)
        if length <= 0.0:
            continue
        for a in range(3):
            d[a] /= length
        ei = int(np.floor((ends[r, 0] - lo[0]) / size))
        ej = int(np.floor((ends[r, 1] - lo[1]) / size))
        ek = int(np.floor((ends[r, 2] - lo[2]) / size))
        m = traverse(origin, d, length, lo, size, shape, cells)
        for q in range(m):
            i, j, k = cells[q, 0], cells[q, 1], cells[q, 2]
            if hit[r] and i == ei and j == ej and k == ek:
                break  # the end voxel: occupied, not free
            c = (i * ny + j) * nz + k
            if scan_mark[c] == 0:
                touched_buf[n_touched] = c
                n_touched += 1
                scan_mark[c] = 1
    for q in range(n_touched):
        c = touched_buf[q]
        value = log_odds[c] + (l_hit if scan_mark[c] == 2 else l_miss)
        log_odds[c] = min(max(value, l_min), l_max)
        known[c] = True
        scan_mark[c] = 0
    return n_touched


@njit(cache=True, inline="always")
def _entropy(p):
    if p <= 0.0 or p >= 1.0:
        return 0.0
    return -p * np.log(p) - (1.0 - p) * np.log(1.0 - p)


@njit(cache=True, parallel=True)
def ig_rays(prob, known, origins, dirs, view_of_ray, max_range, lo, size, shape, occupied_above,
            visibility_stop, out):
    """Per-ray sums of the six information-gain terms (DESIGN §3) into `out` (n_rays, 7);
    column 6 counts the voxels traversed. Rays stop at max range, at the first voxel with
    P_o > `occupied_above` (that voxel included), or once visibility < `visibility_stop`."""
    ny, nz = shape[1], shape[2]
    n_rays = dirs.shape[0]
    max_cells = shape[0] + shape[1] + shape[2] + 3
    for r in prange(n_rays):
        cells = np.empty((max_cells, 3), np.int64)
        o = origins[view_of_ray[r]]
        m = traverse(o, dirs[r], max_range, lo, size, shape, cells)
        visibility = 1.0
        entropy_sum = 0.0
        occlusion = 0.0
        unobserved = 0.0
        unobserved_entropy = 0.0
        rear_voxel = 0.0
        rear_entropy = 0.0
        run = 0.0            # P_v H summed over the current contiguous unknown run
        previous_unknown = False
        count = 0
        for q in range(m):
            c = (cells[q, 0] * ny + cells[q, 1]) * nz + cells[q, 2]
            p = prob[c]
            unknown = not known[c]
            h = _entropy(p)
            count += 1
            entropy_sum += h
            occlusion += visibility * h
            occupied = p > occupied_above
            if unknown:
                unobserved += 1.0
                unobserved_entropy += visibility * h
                run += visibility * h
            if occupied:
                if previous_unknown:
                    rear_voxel += 1.0
                    rear_entropy += run
                break
            if not unknown:
                run = 0.0
            previous_unknown = unknown
            visibility *= 1.0 - p
            if visibility < visibility_stop:
                break
        out[r, 0] = entropy_sum
        out[r, 1] = occlusion
        out[r, 2] = unobserved
        out[r, 3] = unobserved_entropy
        out[r, 4] = rear_voxel
        out[r, 5] = rear_entropy
        out[r, 6] = count


@njit(cache=True)
def reduce_views(per_ray, view_of_ray, n_views):
    """Sum per-ray terms per view; average entropy = entropy sum / voxels traversed."""
    out = np.zeros((n_views, N_METRICS))
    counts = np.zeros(n_views)
    for r in range(per_ray.shape[0]):
        v = view_of_ray[r]
        for a in range(N_METRICS):
            out[v, a] += per_ray[r, a]
        counts[v] += per_ray[r, 6]
    for v in range(n_views):
        out[v, 0] = out[v, 0] / counts[v] if counts[v] > 0 else 0.0
    return out
