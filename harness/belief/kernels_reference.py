"""Pure-numpy reference of the `occlusion_aware` metric (vectorised over rays, stepping
all rays through the grid in lockstep). It exists to check and to benchmark the compiled
kernels in `harness.belief.ig_kernels`; nothing else uses it."""

from __future__ import annotations

import numpy as np


def occlusion_aware_numpy(prob, known, origins, dirs, view_of_ray, max_range, lo, size, shape,
                          occupied_above=0.5):
    """Per-view sum over rays of `P_v(x) H(x)`, as `ig_kernels.ig_cells` column 1."""
    lo = np.asarray(lo, float)
    shape = np.asarray(shape)
    hi = lo + shape * size
    o = origins[view_of_ray]
    d = dirs
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - o) / d
        tb = (hi - o) / d
    t_near = np.where(d != 0, np.minimum(ta, tb), -np.inf)
    t_far = np.where(d != 0, np.maximum(ta, tb), np.inf)
    outside = (d == 0) & ((o < lo) | (o >= hi))
    t0 = np.maximum(t_near.max(axis=1), 0.0)
    t1 = np.minimum(t_far.min(axis=1), max_range)
    alive = (t0 <= t1) & ~outside.any(axis=1)
    idx = np.clip(np.floor((o + d * t0[:, None] - lo) / size).astype(np.int64), 0, shape - 1)
    step = np.sign(d).astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        boundary = lo + (idx + (step > 0)) * size
        tmax = np.where(d != 0, (boundary - o) / d, np.inf)
        tdelta = np.where(d != 0, size / np.abs(d), np.inf)
    visibility = np.ones(len(d))
    total = np.zeros(len(d))
    rows = np.arange(len(d))
    for _ in range(int(shape.sum()) + 3):
        if not alive.any():
            break
        linear = (idx[:, 0] * shape[1] + idx[:, 1]) * shape[2] + idx[:, 2]
        p = np.where(alive, prob[np.where(alive, linear, 0)], 0.5)
        with np.errstate(divide="ignore", invalid="ignore"):
            h = np.where((p > 0) & (p < 1), -p * np.log(p) - (1 - p) * np.log(1 - p), 0.0)
        total += np.where(alive, visibility * h, 0.0)
        alive &= ~(p > occupied_above)
        visibility *= 1 - p
        axis = np.argmin(tmax, axis=1)  # ties: lowest axis first, as the kernel
        t_next = tmax[rows, axis]
        alive &= t_next < t1
        idx[rows, axis] += step[rows, axis]
        alive &= (idx[rows, axis] >= 0) & (idx[rows, axis] < shape[axis])
        tmax[rows, axis] += tdelta[rows, axis]
    return np.bincount(view_of_ray, weights=total, minlength=view_of_ray.max() + 1)
