"""Compiled information-gain kernels (numba, `cache=True`) with plain array arguments.

`ig_rays` walks candidate rays voxel by voxel (exact Amanatides-Woo, ties step x, then y,
then z) through the belief's (P_o, H) table and sums the six metrics of docs/design.md, until
the first occupied voxel (included), max range, the grid's edge, or visibility below the
stop, reading the table through the belief's palette while it has one. It evaluates
only the rays flagged dirty. For a fixed set of poses (a pose graph's
nodes), `ray_sequences` stores every ray's voxels in walking order, `ig_sequences` sums
along them through the belief's palette (the same sums, bit for bit: both kernels share
`_read` and `_voxel`), `index_sequences` builds the inverted index voxel -> rays crossing
it, and `mark_dirty` uses it to flag exactly the rays that cross a voxel whose value
changed: a ray not flagged keeps sums identical to a fresh evaluation.

Ray r = v * R + k is direction k of view v. Columns of a ray's sums: the six `METRICS`,
then the number of voxels read, then any plug-in metrics: `harness.belief.metrics`
compiles a variant of `ig_rays` from this source with their per-voxel functions inserted
at the `# metric hooks` lines, so they are summed in the same walk over the rays."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..compiled import threaded
from .kernels import N_METRICS, segment_next, segment_start

N_SUMS = N_METRICS + 1
_FAST = False  # strict IEEE: every kernel walks a ray through exactly the same voxels


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _ray_start(v, k, origins, rotations, directions, max_range, lo, size, shape):
    """`segment_start` of ray k of view v: its direction rotated into the world frame."""
    ex, ey, ez = directions[k, 0], directions[k, 1], directions[k, 2]
    dx = rotations[v, 0, 0] * ex + rotations[v, 0, 1] * ey + rotations[v, 0, 2] * ez
    dy = rotations[v, 1, 0] * ex + rotations[v, 1, 1] * ey + rotations[v, 1, 2] * ez
    dz = rotations[v, 2, 0] * ex + rotations[v, 2, 1] * ey + rotations[v, 2, 2] * ez
    return segment_start(origins[v, 0], origins[v, 1], origins[v, 2], dx, dy, dz, max_range, lo, size, shape)


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FAST)
def _read(p, h, rpg_ig):
    """(P_o, H, unknown) of a voxel's table entry (P_o negated while never observed)."""
    unknown = p < 0.0
    if unknown:
        p = -p
    if rpg_ig:
        unknown = 0.2 <= p <= 0.8
    return p, h, unknown


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FAST)
def _voxel(p, h, unknown, rpg_ig, occupied_above, visibility_stop, visibility, run, previous_unknown,
           entropy_sum, occlusion, unobserved, unobserved_entropy, rear_voxel, rear_entropy):
    """One voxel of a ray's walk: the running sums after it, and whether the walk stops
    there (an occupied voxel, included; or visibility below the stop). `run` is P_v H
    summed over the current contiguous unknown run. Shared by every IG kernel, so each
    sums the same operations in the same order."""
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
        if rpg_ig:
            rear_entropy += vh
        return (True, rpg_ig, visibility, run, previous_unknown, entropy_sum, occlusion, unobserved,
                unobserved_entropy, rear_voxel, rear_entropy)
    if not unknown:
        run = 0.0
    visibility *= 1.0 - p
    return (visibility < visibility_stop, False, visibility, run, unknown, entropy_sum, occlusion, unobserved,
            unobserved_entropy, rear_voxel, rear_entropy)


# a ray's walk before its first voxel: visibility, run (P_v H summed over the current
# contiguous unknown run), previous voxel unknown, ended on an occupied voxel, voxels read,
# then the six sums
_START = (1.0, 0.0, False, False, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _store(sums, r, rpg_ig, ended_occupied, count, entropy_sum, occlusion, unobserved, unobserved_entropy,
           rear_voxel, rear_entropy):
    """Row r of the sums: the six metrics' sums, then the voxels read. With `rpg_ig`, the
    average entropy counts only the rays that end on an occupied voxel."""
    if rpg_ig and not ended_occupied:
        entropy_sum = 0.0
        count = 0
    sums[r, 0] = entropy_sum
    sums[r, 1] = occlusion
    sums[r, 2] = unobserved
    sums[r, 3] = unobserved_entropy
    sums[r, 4] = rear_voxel
    sums[r, 5] = rear_entropy
    sums[r, 6] = count


@threaded(cache=True, nogil=True, error_model="numpy", fastmath=_FAST)
def ig_rays(table, codes, palette, origins, rotations, directions, max_range, lo, size, shape, occupied_above,
            visibility_stop, rpg_ig, rays, dirty, sums):
    """Sums (`N_SUMS` columns) into `sums[r]` of each ray r of `rays` with `dirty[r]`, which
    is then cleared. `table` (n_voxels, 2) float32 holds per voxel (P_o, H(P_o)), P_o
    negated for voxels never observed; the walk reads it through the belief's palette
    (`codes[c]` indexes `palette`'s rows, the same bits in a quarter of the memory), or
    directly when `codes` is empty (no palette). With `rpg_ig`, the semantics of Isler et al.'s code:
    a voxel is unknown while 0.2 <= P_o <= 0.8 (observed or not); average entropy counts
    only the rays that end on an occupied voxel; the rear-side entropy adds the occupied end
    voxel's own term. Returns how many rays were evaluated."""
    n_dirs = directions.shape[0]
    evaluated = 0
    for q in prange(rays.shape[0]):
        r = rays[q]
        if not dirty[r]:
            continue
        dirty[r] = False
        evaluated += 1
        v = r // n_dirs
        inside, i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end = _ray_start(
            v, r - v * n_dirs, origins, rotations, directions, max_range, lo, size, shape)
        (visibility, run, previous_unknown, ended_occupied, count, entropy_sum, occlusion, unobserved,
         unobserved_entropy, rear_voxel, rear_entropy) = _START
        # metric hooks: start
        ny, nz = shape[1], shape[2]
        coded = codes.shape[0] > 0
        while inside:
            c = (i * ny + j) * nz + k
            if coded:
                e = codes[c]
                p, h, unknown = _read(palette[e, 0], palette[e, 1], rpg_ig)
            else:
                p, h, unknown = _read(table[c, 0], table[c, 1], rpg_ig)
            count += 1
            # metric hooks: voxel
            (stop, ended_occupied, visibility, run, previous_unknown, entropy_sum, occlusion, unobserved,
             unobserved_entropy, rear_voxel, rear_entropy) = _voxel(
                p, h, unknown, rpg_ig, occupied_above, visibility_stop, visibility, run, previous_unknown,
                entropy_sum, occlusion, unobserved, unobserved_entropy, rear_voxel, rear_entropy)
            if stop:
                break
            inside, i, j, k, ti, tj, tk = segment_next(i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end,
                                                       shape)
        _store(sums, r, rpg_ig, ended_occupied, count, entropy_sum, occlusion, unobserved, unobserved_entropy,
               rear_voxel, rear_entropy)
        # metric hooks: store
    return evaluated


@threaded(cache=True, nogil=True, error_model="numpy", fastmath=_FAST)
def ig_sequences(codes, palette, offsets, first, steps, strides, occupied_above, visibility_stop, rpg_ig, rays,
                 dirty, sums):
    """`ig_rays` over rays whose voxels are known in advance (`ray_sequences`), reading the
    belief through its palette (`codes[c]` indexes `palette`'s (P_o, H) rows, the exact
    entries of the IG table): the same voxels, operations and order, so the same sums, bit
    for bit, without the per-voxel stepping decisions."""
    evaluated = 0
    for q in prange(rays.shape[0]):
        r = rays[q]
        if not dirty[r]:
            continue
        dirty[r] = False
        evaluated += 1
        (visibility, run, previous_unknown, ended_occupied, count, entropy_sum, occlusion, unobserved,
         unobserved_entropy, rear_voxel, rear_entropy) = _START
        c = first[r]
        for s in range(offsets[r], offsets[r + 1]):
            c += strides[steps[s]]
            e = codes[c]
            p, h, unknown = _read(palette[e, 0], palette[e, 1], rpg_ig)
            count += 1
            (stop, ended_occupied, visibility, run, previous_unknown, entropy_sum, occlusion, unobserved,
             unobserved_entropy, rear_voxel, rear_entropy) = _voxel(
                p, h, unknown, rpg_ig, occupied_above, visibility_stop, visibility, run, previous_unknown,
                entropy_sum, occlusion, unobserved, unobserved_entropy, rear_voxel, rear_entropy)
            if stop:
                break
        _store(sums, r, rpg_ig, ended_occupied, count, entropy_sum, occlusion, unobserved, unobserved_entropy,
               rear_voxel, rear_entropy)
    return evaluated


@threaded(cache=True, nogil=True, error_model="numpy", fastmath=_FAST)
def ray_sequences(origins, rotations, directions, max_range, lo, size, shape, offsets, first, steps):
    """The voxels of every ray of every view, as `ig_rays` walks them to max range or the
    grid's edge, one byte per voxel: with `steps` empty, counts each ray's voxels into
    `offsets[r + 1]`; otherwise (offsets then cumulative) writes ray r's first voxel into
    `first[r]` and, from `steps[offsets[r]]` on, the step to each voxel as an index into
    `sequence_strides(shape)` (6: no step, for the first)."""
    n_dirs = directions.shape[0]
    fill = steps.shape[0] > 0
    ny, nz = shape[1], shape[2]
    for r in prange(origins.shape[0] * n_dirs):
        v = r // n_dirs
        inside, i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end = _ray_start(
            v, r - v * n_dirs, origins, rotations, directions, max_range, lo, size, shape)
        n = offsets[r] if fill else 0
        if fill:
            first[r] = (i * ny + j) * nz + k
        code = 6
        while inside:
            if fill:
                steps[n] = code
            n += 1
            pi, pj = i, j
            inside, i, j, k, ti, tj, tk = segment_next(i, j, k, si, sj, sk, ti, tj, tk, di, dj, dk, t_end,
                                                       shape)
            if i != pi:
                code = 0 if i > pi else 1
            elif j != pj:
                code = 2 if j > pj else 3
            else:
                code = 4 if sk > 0 else 5
        if not fill:
            offsets[r + 1] = n


def sequence_strides(shape) -> np.ndarray:
    """The linear-index change of each step code of `ray_sequences`."""
    ny, nz = int(shape[1]), int(shape[2])
    return np.array([ny * nz, -ny * nz, nz, -nz, 1, -1, 0], np.int64)


@threaded(cache=True, nogil=True)
def index_sequences(ray_offsets, first, steps, strides, parts, offsets, ray_ids):
    """The inverted index of the rays of `ray_sequences`: with `ray_ids` empty, counts the
    rays crossing each voxel into `offsets[c + 1]`; otherwise (offsets then holding the
    cumulative starts) writes ray ids voxel by voxel, in ray order, into `ray_ids`. The
    voxels are split into `parts` ranges, each filled by one thread reading every ray."""
    n_voxels = offsets.shape[0] - 1
    fill = ray_ids.shape[0] > 0
    span = (n_voxels + parts - 1) // parts
    for part in prange(parts):
        lo, hi = part * span, min(n_voxels, (part + 1) * span)
        cursor = offsets[lo:hi].copy() if fill else offsets[:0]
        for r in range(first.shape[0]):
            c = first[r]
            for s in range(ray_offsets[r], ray_offsets[r + 1]):
                c += strides[steps[s]]
                if lo <= c < hi:
                    if fill:
                        ray_ids[cursor[c - lo]] = r
                        cursor[c - lo] += 1
                    else:
                        offsets[c + 1] += 1


@threaded(cache=True, nogil=True)
def mark_dirty(changed, offsets, ray_ids, dirty, most):
    """Flag every ray that crosses one of the `changed` voxels, or every ray when the
    changed voxels have more than `most` crossings (flagging them would cost more than
    walking the few rays left). Threads only ever set flags to True, so the flags do not
    depend on their order."""
    crossings = 0
    for q in prange(changed.shape[0]):
        crossings += offsets[changed[q] + 1] - offsets[changed[q]]
    if crossings > most:
        dirty[:] = True
        return
    for q in prange(changed.shape[0]):
        c = changed[q]
        for i in range(offsets[c], offsets[c + 1]):
            dirty[ray_ids[i]] = True


@threaded(cache=True, nogil=True)
def reduce_views(sums, views, n_dirs):
    """Per-view metrics (len(views), 6) from the per-ray sums of view v (rows v * n_dirs ..
    v * n_dirs + n_dirs - 1); average entropy = entropy sum / voxels read."""
    out = np.zeros((views.shape[0], N_METRICS))
    for q in prange(views.shape[0]):
        v = views[q]
        count = 0.0
        for r in range(v * n_dirs, (v + 1) * n_dirs):
            for a in range(N_METRICS):
                out[q, a] += sums[r, a]
            count += sums[r, 6]
        out[q, 0] = out[q, 0] / count if count > 0 else 0.0
    return out
