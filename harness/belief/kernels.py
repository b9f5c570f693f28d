"""Compiled hot loops (numba, `cache=True`) with plain array arguments: exact voxel ray
traversal (Amanatides-Woo), the occupancy update of one measurement, and the batch of
information-gain metrics for many candidate views.

Grid convention (as `harness.sensing.voxels.Grid`): voxel (i, j, k) spans `lo + [i, i+1) * size`
on each axis; linear index `(i * ny + j) * nz + k`."""

from __future__ import annotations

import os

# numba picks TBB when a TBB library is installed, and warns and falls back when that one
# is too old (open3d's dependencies bring one). The kernels are called from one thread per
# process, for which the built-in work queue is enough.
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")

import numpy as np  # noqa: E402
from numba import njit, prange  # noqa: E402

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


@njit(cache=True, parallel=True, nogil=True)
def integrate_scan(log_odds, prob, table, known, scan_mark, origin, ends, hit, lo, size, shape,
                   l_hit, l_miss, l_min, l_max):
    """Update the belief from one scan, OctoMap style: the voxel of each hit end point is
    occupied, the voxels a ray crosses before its end voxel are free; each voxel is
    updated at most once per scan and occupied wins over free. `ends` (R, 3) world end
    points, `hit` (R,) bool. Updates log-odds, probability, the IG table (P, H) and the
    known flags; `scan_mark` (all zero) is scratch. Returns the number of voxels updated.

    Rays are traversed in parallel: they only ever raise a voxel's mark from 0 (untouched)
    to 1 (free), after the occupied marks (2) are set, so the result does not depend on
    the order in which threads run."""
    nx, ny, nz = shape[0], shape[1], shape[2]
    for r in range(ends.shape[0]):  # occupied end voxels first (they take precedence)
        if not hit[r]:
            continue
        i = int(np.floor((ends[r, 0] - lo[0]) / size))
        j = int(np.floor((ends[r, 1] - lo[1]) / size))
        k = int(np.floor((ends[r, 2] - lo[2]) / size))
        if 0 <= i < nx and 0 <= j < ny and 0 <= k < nz:
            scan_mark[(i * ny + j) * nz + k] = 2
    max_cells = nx + ny + nz + 3
    for r in prange(ends.shape[0]):
        cells = np.empty((max_cells, 3), np.int64)
        d = np.empty(3)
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
                scan_mark[c] = 1
    touched = 0
    for c in prange(scan_mark.shape[0]):
        mark = scan_mark[c]
        if mark == 0:
            continue
        value = log_odds[c] + (l_hit if mark == 2 else l_miss)
        value = min(max(value, l_min), l_max)
        log_odds[c] = value
        p = 1.0 / (1.0 + np.exp(-value))
        prob[c] = p
        table[c, 0] = p
        table[c, 1] = -p * np.log(p) - (1.0 - p) * np.log(1.0 - p)
        known[c] = True
        scan_mark[c] = 0
        touched += 1
    return touched


@njit(cache=True, parallel=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def ig_rays(table, origins, rotations, directions, max_range, lo, size, shape, occupied_above,
            visibility_stop, out):
    """Per-ray sums of the six information-gain terms (DESIGN §3) into `out` (V * R, 7)
    for V views at `origins` (V, 3) with camera-to-world `rotations` (V, 3, 3), each
    casting the sensor-frame `directions` (R, 3); column 6 counts the voxels traversed. `table` (n_voxels, 2) float32 holds per voxel
    (P_o, H(P_o)), with P_o negated for unknown voxels: one cache line serves both. Rays stop at max
    range, at the first voxel with P_o > `occupied_above` (that voxel included), or once
    visibility < `visibility_stop`. The traversal is `traverse`, inlined on the linear
    index (the hot loop: no buffers, no logarithms)."""
    nx, ny, nz = shape[0], shape[1], shape[2]
    hix, hiy, hiz = lo[0] + nx * size, lo[1] + ny * size, lo[2] + nz * size
    n_dirs = directions.shape[0]
    for r in prange(origins.shape[0] * n_dirs):
        for a in range(7):
            out[r, a] = 0.0
        v = r // n_dirs
        k = r - v * n_dirs
        ox, oy, oz = origins[v, 0], origins[v, 1], origins[v, 2]
        ex, ey, ez = directions[k, 0], directions[k, 1], directions[k, 2]
        dx = rotations[v, 0, 0] * ex + rotations[v, 0, 1] * ey + rotations[v, 0, 2] * ez
        dy = rotations[v, 1, 0] * ex + rotations[v, 1, 1] * ey + rotations[v, 1, 2] * ez
        dz = rotations[v, 2, 0] * ex + rotations[v, 2, 1] * ey + rotations[v, 2, 2] * ez
        # clip the segment [0, max_range] to the grid box
        t0, t1 = 0.0, max_range
        empty = False
        for (o_, d_, l_, h_) in ((ox, dx, lo[0], hix), (oy, dy, lo[1], hiy), (oz, dz, lo[2], hiz)):
            if d_ != 0.0:
                ta = (l_ - o_) / d_
                tb = (h_ - o_) / d_
                if ta > tb:
                    ta, tb = tb, ta
                t0 = max(t0, ta)
                t1 = min(t1, tb)
            elif o_ < l_ or o_ >= h_:
                empty = True
        if empty or t0 > t1:
            continue
        ix = min(max(int(np.floor((ox + dx * t0 - lo[0]) / size)), 0), nx - 1)
        iy = min(max(int(np.floor((oy + dy * t0 - lo[1]) / size)), 0), ny - 1)
        iz = min(max(int(np.floor((oz + dz * t0 - lo[2]) / size)), 0), nz - 1)
        sx = 1 if dx > 0 else (-1 if dx < 0 else 0)
        sy = 1 if dy > 0 else (-1 if dy < 0 else 0)
        sz = 1 if dz > 0 else (-1 if dz < 0 else 0)
        tmx = (lo[0] + (ix + (sx > 0)) * size - ox) / dx if sx != 0 else INF
        tmy = (lo[1] + (iy + (sy > 0)) * size - oy) / dy if sy != 0 else INF
        tmz = (lo[2] + (iz + (sz > 0)) * size - oz) / dz if sz != 0 else INF
        tdx = size / abs(dx) if sx != 0 else INF
        tdy = size / abs(dy) if sy != 0 else INF
        tdz = size / abs(dz) if sz != 0 else INF
        stride_x, stride_y = sx * ny * nz, sy * nz
        c = (ix * ny + iy) * nz + iz
        visibility = 1.0
        entropy_sum = occlusion = unobserved = unobserved_entropy = rear_voxel = rear_entropy = 0.0
        run = 0.0            # P_v H summed over the current contiguous unknown run
        previous_unknown = False
        count = 0
        while True:
            p = table[c, 0]
            h = table[c, 1]
            unknown = p < 0.0
            if unknown:
                p = -p
            count += 1
            entropy_sum += h
            vh = visibility * h
            occlusion += vh
            if unknown:
                unobserved += 1.0
                unobserved_entropy += vh
                run += vh
            if p > occupied_above:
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
            # step to the next voxel: the axis whose boundary comes first (ties: x, y, z)
            if tmy < tmx:
                axis = 2 if tmz < tmy else 1
            else:
                axis = 2 if tmz < tmx else 0
            if axis == 0:
                if tmx >= t1:
                    break
                ix += sx
                if ix < 0 or ix >= nx:
                    break
                c += stride_x
                tmx += tdx
            elif axis == 1:
                if tmy >= t1:
                    break
                iy += sy
                if iy < 0 or iy >= ny:
                    break
                c += stride_y
                tmy += tdy
            else:
                if tmz >= t1:
                    break
                iz += sz
                if iz < 0 or iz >= nz:
                    break
                c += sz
                tmz += tdz
        out[r, 0] = entropy_sum
        out[r, 1] = occlusion
        out[r, 2] = unobserved
        out[r, 3] = unobserved_entropy
        out[r, 4] = rear_voxel
        out[r, 5] = rear_entropy
        out[r, 6] = count


@njit(cache=True, parallel=True, nogil=True)
def reduce_views(per_ray, n_views):
    """Sum per-ray terms per view (rays of view v are rows v*R .. v*R + R - 1); average
    entropy = entropy sum / voxels traversed. Returns (V, 6)."""
    n_dirs = per_ray.shape[0] // n_views
    out = np.zeros((n_views, N_METRICS))
    for v in prange(n_views):
        count = 0.0
        for r in range(v * n_dirs, (v + 1) * n_dirs):
            for a in range(N_METRICS):
                out[v, a] += per_ray[r, a]
            count += per_ray[r, 6]
        out[v, 0] = out[v, 0] / count if count > 0 else 0.0
    return out
