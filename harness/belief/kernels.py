"""Compiled hot loops (numba, `cache=True`) with plain array arguments: exact voxel ray
traversal (Amanatides-Woo) and the occupancy update of one measurement. The
information-gain kernels are in `ig_kernels`.

The per-voxel step (`segment_next`, and the information gain's `_read` and `_voxel`) is
inlined in numba's IR (`inline="always"`), which its loops run measurably faster with; the
helpers called once per ray or per kernel are left to LLVM to inline, which compiles in a
fraction of the time (numba re-types an inlined function at every call site).

Grid convention (as `harness.sensing.voxels.Grid`): voxel (i, j, k) spans `lo + [i, i+1) * size`
on each axis; linear index `(i * ny + j) * nz + k`."""

from __future__ import annotations


# The threading layer is set in `harness/__init__.py`, before any kernel compiles: numba's
# workqueue, which is not safe to enter from several threads of a process at once. The
# kernels are called from one thread per process (the Dask executor refuses workers with
# several task threads); their parallel loops use the threads of that process's budget.
import numpy as np
from numba import njit, prange

from ..compiled import threaded
from ..contracts.policy import METRIC_COLUMNS
from .palette import SENTINEL, insert, probe

INF = np.inf
_UPDATE_BLOCK = 8192  # voxels per block of the update pass of `integrate_marks`
_CACHE_SLOTS = 64  # its per-block cache of log-odds -> (p, H)
_PENDING = 32  # per block: voxels (and rows) new to the palette listed (more: the block is scanned)
N_METRICS = 6
METRICS = METRIC_COLUMNS  # the columns of a belief's `ig_nodes`, named in the policy contract


@njit(cache=True)
def _axis_start(o, d, t0, lo, size, n):
    """(index, step, t of the next boundary, t per voxel) along one axis at entry `t0`."""
    i = min(max(int(np.floor((o + d * t0 - lo) / size)), 0), n - 1)
    if d > 0:
        return i, 1, (lo + (i + 1) * size - o) / d, size / d
    if d < 0:
        return i, -1, (lo + i * size - o) / d, -size / d
    return i, 0, INF, INF


@njit(cache=True)
def segment_start(ox, oy, oz, dx, dy, dz, length, lo, size, shape):
    """The exact voxel walk (Amanatides-Woo) of the segment o + t d, t in [0, length]
    (d unit), at its first voxel in the grid: (inside, i, j, k, si, sj, sk, ti, tj, tk,
    di, dj, dk, t_end). Inlined into each kernel (and compiled with its flags)."""
    t0, t1 = 0.0, length
    inside = True
    for (o, d, l, n) in ((ox, dx, lo[0], shape[0]), (oy, dy, lo[1], shape[1]), (oz, dz, lo[2], shape[2])):
        h = l + n * size
        if d != 0.0:
            ta = (l - o) / d
            tb = (h - o) / d
            if ta > tb:
                ta, tb = tb, ta
            t0 = max(t0, ta)
            t1 = min(t1, tb)
        elif o < l or o >= h:
            inside = False
    inside = inside and t0 <= t1
    i, si, ti, di = _axis_start(ox, dx, t0, lo[0], size, shape[0])
    j, sj, tj, dj = _axis_start(oy, dy, t0, lo[1], size, shape[1])
    k, sk, tk, dk = _axis_start(oz, dz, t0, lo[2], size, shape[2])
    return inside, i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t1


@njit(cache=True, inline="always")
def segment_next(i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end, shape):
    """The next voxel of the walk: across the boundary that comes first (ties: x, then y,
    then z, so a voxel touched only at an edge is included). Returns (inside, i, j, k,
    ti, tj, tk); `inside` is False past the segment's end or the grid."""
    if tj < ti:
        axis = 2 if tk < tj else 1
    else:
        axis = 2 if tk < ti else 0
    if axis == 0:
        if ti >= t_end:
            return False, i, j, k, ti, tj, tk
        i += si
        return 0 <= i < shape[0], i, j, k, ti + di, tj, tk
    if axis == 1:
        if tj >= t_end:
            return False, i, j, k, ti, tj, tk
        j += sj
        return 0 <= j < shape[1], i, j, k, ti, tj + dj, tk
    if tk >= t_end:
        return False, i, j, k, ti, tj, tk
    k += sk
    return 0 <= k < shape[2], i, j, k, ti, tj, tk + dk


@njit(cache=True)
def traverse(o, d, length, lo, size, shape, out):
    """Voxels crossed by the segment o + t d (d unit), t in [0, length], in order, written
    as (i, j, k) rows into `out` (m, 3); returns how many. Exact: every voxel whose
    interior the segment passes through; where it crosses an edge or corner exactly, it
    steps x first, then y, then z (so one voxel touched only at that edge is included)."""
    inside, i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end = segment_start(
        o[0], o[1], o[2], d[0], d[1], d[2], length, lo, size, shape)
    n = 0
    while inside and n < out.shape[0]:
        out[n, 0] = i
        out[n, 1] = j
        out[n, 2] = k
        n += 1
        inside, i, j, k, ti, tj, tk = segment_next(i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end, shape)
    return n


@threaded(cache=True, nogil=True)
def mark_scan(scan_mark, origin, ends, hit, lo, size, shape):
    """Mark the voxels of one scan, OctoMap style, in `scan_mark` (all zero before): 2 at
    the voxel of each hit end point (occupied), 1 at the voxels a ray crosses before its
    end voxel (free) unless marked 2 (occupied wins over free). `ends` (R, 3) world end
    points, `hit` (R,) bool. Depends on the measurement and the grid only, not the belief.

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
    for r in prange(ends.shape[0]):
        dx, dy, dz = ends[r, 0] - origin[0], ends[r, 1] - origin[1], ends[r, 2] - origin[2]
        length = np.sqrt(dx * dx + dy * dy + dz * dz)
        if length <= 0.0:
            continue
        dx, dy, dz = dx / length, dy / length, dz / length
        ei = int(np.floor((ends[r, 0] - lo[0]) / size))
        ej = int(np.floor((ends[r, 1] - lo[1]) / size))
        ek = int(np.floor((ends[r, 2] - lo[2]) / size))
        inside, i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end = segment_start(
            origin[0], origin[1], origin[2], dx, dy, dz, length, lo, size, shape)
        while inside:
            if hit[r] and i == ei and j == ej and k == ek:
                break  # the end voxel: occupied, not free
            c = (i * ny + j) * nz + k
            if scan_mark[c] == 0:
                scan_mark[c] = 1
            inside, i, j, k, ti, tj, tk = segment_next(i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end,
                                                       shape)


@njit(cache=True, nogil=True)  # serial: a pass over bytes, and parallel=True costs seconds of compiling
def pack_marks(scan_mark, packed):
    """`scan_mark`'s marks (0, 1, 2) at 2 bits per voxel into `packed` (ceil(n / 4),) uint8."""
    n = scan_mark.shape[0]
    for q in prange(packed.shape[0]):
        byte = 0
        for s in range(4):
            c = 4 * q + s
            if c < n:
                byte |= scan_mark[c] << (2 * s)
        packed[q] = byte


@njit(cache=True, nogil=True)  # serial: a pass over bytes, and parallel=True costs seconds of compiling
def unpack_marks(packed, scan_mark):
    """The inverse of `pack_marks`: `scan_mark` from `packed`."""
    n = scan_mark.shape[0]
    for q in prange(packed.shape[0]):
        byte = packed[q]
        for s in range(4):
            c = 4 * q + s
            if c < n:
                scan_mark[c] = (byte >> (2 * s)) & 3


@threaded(cache=True, nogil=True)
def integrate_marks(log_odds, prob, table, known, scan_mark, stamps, version, l_hit, l_miss, l_min, l_max, rows,
                    codes, keys, slots, palette_state):
    """Update the belief from one scan's marks (`mark_scan`): each marked voxel once, by
    `l_hit` where marked occupied, `l_miss` where free, clamped to [l_min, l_max]. Updates
    log-odds, probability, the IG table (P, H) and the known flags, sets `stamps` to
    `version` where a voxel's value changed (a clamped voxel marked again keeps its value
    and stamp) and clears `scan_mark`. Returns the number of voxels updated. While
    `palette_state[1]`, also codes each changed voxel's table row (`rows`: the table's rows
    as 64-bit keys) into the palette (`codes`, `keys`, `slots`, `palette_state[0]`
    entries; `harness.belief.palette`): rows already in it in the parallel pass, new ones
    in a serial pass after it, in voxel order."""
    # the voxels in blocks, each with a small cache value -> (p, H): a scan moves most voxels
    # to a handful of log-odds values, and the same value always gives the same p and H
    n = scan_mark.shape[0]
    n_blocks = (n + _UPDATE_BLOCK - 1) // _UPDATE_BLOCK
    counts = np.zeros(n_blocks, np.int64)
    pending = np.zeros(n_blocks, np.int64)  # per block: voxels left to code, the first _PENDING listed
    listed = np.empty((n_blocks, _PENDING), np.int64)
    fresh = np.zeros(n_blocks, np.int64)  # per block: rows new to the palette, the first _PENDING listed
    fresh_rows = np.empty((n_blocks, _PENDING), np.uint64)
    coded = palette_state[1] != 0
    scale = (_CACHE_SLOTS - 1) / (l_max - l_min)
    # one allocation each, not one per block; element by element, here and below, not numpy's
    # whole-array methods and masks: each compiles an implementation of its own (seconds)
    caches_value = np.empty((n_blocks, _CACHE_SLOTS))
    caches_p = np.empty((n_blocks, _CACHE_SLOTS))
    caches_h = np.empty((n_blocks, _CACHE_SLOTS))
    caches_code = np.empty((n_blocks, _CACHE_SLOTS), np.int64)
    scratch_rows = np.empty((n_blocks, 2), np.float32)
    for b in prange(n_blocks):
        cached_value, cached_p, cached_h, cached_code = caches_value[b], caches_p[b], caches_h[b], caches_code[b]
        for slot in range(_CACHE_SLOTS):
            cached_value[slot] = np.nan
        row = scratch_rows[b]
        row_bits = row.view(np.uint64)
        updated = new = new_rows = 0
        for c in range(b * _UPDATE_BLOCK, min(n, (b + 1) * _UPDATE_BLOCK)):
            mark = scan_mark[c]
            if mark == 0:
                continue
            scan_mark[c] = 0
            updated += 1
            value = log_odds[c] + (l_hit if mark == 2 else l_miss)
            value = min(max(value, l_min), l_max)
            if value == log_odds[c] and known[c]:
                continue  # at the clamp: p and H are what this kernel computed from this value before
            log_odds[c] = value
            slot = int((value - l_min) * scale)
            if cached_value[slot] != value:
                p = 1.0 / (1.0 + np.exp(-value))
                cached_value[slot] = value
                cached_p[slot] = p
                cached_h[slot] = -p * np.log(p) - (1.0 - p) * np.log(1.0 - p)
                if coded:  # only read the palette here: threads run this loop at once
                    row[0] = p
                    row[1] = cached_h[slot]
                    code, _ = probe(keys, slots, row_bits[0])
                    cached_code[slot] = code if code >= 0 else SENTINEL
                    if code < 0:
                        if new_rows < _PENDING:
                            fresh_rows[b, new_rows] = row_bits[0]
                        new_rows += 1
            p = cached_p[slot]
            prob[c] = p
            table[c, 0] = p
            table[c, 1] = cached_h[slot]
            known[c] = True
            stamps[c] = version
            if coded:
                codes[c] = cached_code[slot]
                if cached_code[slot] == SENTINEL:
                    if new < _PENDING:
                        listed[b, new] = c
                    new += 1
        counts[b] = updated
        pending[b] = new
        fresh[b] = new_rows
    touched = 0
    any_pending = False
    for b in range(n_blocks):
        touched += counts[b]
        any_pending = any_pending or pending[b] > 0
    if coded and any_pending:
        # the rows new to the palette, serially in block order and first-seen order within
        # a block (so the codes do not depend on threads); a block that met more new rows
        # than it listed adds its voxels' rows in voxel order
        entries = palette_state[0]
        for b in range(n_blocks):
            listed_only = fresh[b] <= _PENDING
            first, last = b * _UPDATE_BLOCK, min(n, (b + 1) * _UPDATE_BLOCK)
            for q in range(fresh[b] if listed_only else last - first):
                if listed_only:
                    key = fresh_rows[b, q]
                elif codes[first + q] == SENTINEL and stamps[first + q] == version:
                    key = rows[first + q]
                else:
                    continue
                code, entries = insert(keys, slots, key, entries)
                if code < 0:
                    palette_state[1] = 0  # more rows than codes: the belief is read from the table
                    return touched
        palette_state[0] = entries
        for b in prange(n_blocks):  # every voxel left uncoded now finds its row
            if not pending[b]:
                continue
            listed_only = pending[b] <= _PENDING
            first, last = b * _UPDATE_BLOCK, min(n, (b + 1) * _UPDATE_BLOCK)
            for q in range(pending[b] if listed_only else last - first):
                c = listed[b, q] if listed_only else first + q
                if codes[c] == SENTINEL and stamps[c] == version:
                    codes[c], _ = probe(keys, slots, rows[c])
    return touched
