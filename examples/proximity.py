"""A metric plug-in: "proximity count" after Isler et al. (ICRA 2016): an unknown voxel
is worth more the closer it is to a voxel believed occupied, since unknown space next to
known surface is likely more surface. Isler et al.'s implementation adds `d_max - d` per
unknown voxel, `d` its distance to the nearest occupied voxel (kept in their octree);
this belief keeps no distance field, so the example looks in the voxel's neighbourhood
of radius `RADIUS` (Chebyshev) instead: `RADIUS + 1 - d`, 0 when nothing occupied is
that close. Summed over the rays' voxels, in the same walk as the built-in metrics."""

from numba import njit

from harness import Metric, register

RADIUS = 2


@njit(inline="always")
def proximity_voxel(p, h, unknown, visibility, table, c, i, j, k, shape, occupied_above):
    if not unknown:
        return 0.0
    nearest = RADIUS + 1
    for di in range(-RADIUS, RADIUS + 1):
        a = i + di
        if a < 0 or a >= shape[0]:
            continue
        for dj in range(-RADIUS, RADIUS + 1):
            b = j + dj
            if b < 0 or b >= shape[1]:
                continue
            for dk in range(-RADIUS, RADIUS + 1):
                e = k + dk
                if e < 0 or e >= shape[2]:
                    continue
                if table[(a * shape[1] + b) * shape[2] + e, 0] > occupied_above:  # known and occupied
                    d = max(abs(di), abs(dj), abs(dk))
                    if d < nearest:
                        nearest = d
    return float(RADIUS + 1 - nearest)


PROXIMITY_COUNT = Metric(proximity_voxel, reduce="sum", reach=RADIUS,
                         description="unknown voxels weighted by closeness to occupied ones")
register("metric", "proximity_count", "proximity:PROXIMITY_COUNT", PROXIMITY_COUNT.description)
