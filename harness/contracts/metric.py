"""The information-gain metric plug-in contract (public API).

A metric is a per-voxel function compiled with numba, registered under an id:

    @numba.njit(inline="always")
    def my_gain(p, h, unknown, visibility, table, c, i, j, k, shape, occupied_above):
        return visibility * h if unknown else 0.0

    MY_GAIN = Metric(my_gain, reduce="sum", description="...")
    registry.register("metric", "my_gain", "my_module:MY_GAIN", "...")

The harness calls `voxel` for every voxel a candidate ray reads, in the same walk as the
built-in six (so the same voxels: from the sensor up to and including the first occupied
voxel, within the belief's range, until the visibility stop), and sums its values over
the ray. Arguments: `p` the voxel's occupancy probability, `h` its entropy (nats),
`unknown` whether it was never observed (or, with rpg_ig semantics, 0.2 <= p <= 0.8),
`visibility` the product of (1 - p) over the voxels before it on the ray, `table` the
belief's (n_voxels, 2) float32 table (column 0: p, negated for unknown voxels; column 1:
h), `c` the voxel's linear index `(i * ny + j) * nz + k`, `(i, j, k)` its grid index,
`shape` the grid shape (int64 array), `occupied_above` the occupied threshold. A view's
value is the sum over its rays (`reduce="sum"`) or that sum divided by the number of
voxels read (`"mean"`, as average entropy is). A function that reads other voxels of
`table` than its own must say how far in `reach` (Chebyshev, in voxels): the per-step
evaluation re-walks a ray when a voxel within `reach` of it changed, so results stay
equal to a fresh evaluation. A registered metric is a heuristic policy
id of the same name and a feature column for the learners (`metrics: [my_gain]`).
The built-in six are registered as metrics too; their sums are the kernel's own columns."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Metric:
    voxel: object = None          # a numba njit function (None: a built-in column)
    reduce: str = "sum"           # "sum" over the rays, or "mean" per voxel read
    description: str = ""
    column: int | None = None     # built-ins only: the kernel's column
    reach: int = 0                # voxels (Chebyshev) around its voxel that `voxel` reads in `table`

    def __post_init__(self):
        if not (isinstance(self.reach, int) and 0 <= self.reach <= 8):
            raise ValueError(f"Metric.reach must be an int in 0..8 (got {self.reach!r})")
        if self.reduce not in ("sum", "mean"):
            raise ValueError(f"Metric.reduce must be 'sum' or 'mean' (got {self.reduce!r})")
        if self.column is None and not hasattr(self.voxel, "py_func"):
            raise ValueError(f"Metric.voxel must be a numba.njit function (got {type(self.voxel).__name__})")
