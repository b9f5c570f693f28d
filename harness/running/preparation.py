"""What a fork server prepares once, for every policy process it forks: the belief's
compiled kernels (`warm_belief_kernels`, also run by `harness.warmup` and by a worker
before its first sandboxed policy) and the current pose graph's rays
(`prepared_node_rays`)."""

from __future__ import annotations

import numpy as np


_WARMED: set = set()


def warm_belief_kernels(geometry, belief_spec, ig: bool = True) -> None:
    """Compile (or load) here, once per process and kind of grid, the belief's kernels a
    policy process will call: a sandboxed process cannot write the compiled-kernel cache
    (it sees the package read-only), so without this every policy process of every run
    would compile them anew on a machine whose cache is cold. Synthetic measurements
    from two nodes, no world content. Without `ig`, the update's kernels only (the
    warm-up's other process compiles the information gain's meanwhile)."""
    key = (geometry.grid.shape[2] == 1, repr(belief_spec))
    if key in _WARMED:
        return
    from ..belief import belief_factory

    belief = belief_factory(belief_spec)(geometry)
    n = len(geometry.positions)
    rays = len(geometry.directions)
    for node in (0, min(1, n - 1)):
        ranges = np.full(rays, 0.9 * geometry.max_range, np.float32)
        hit = np.arange(rays) % 2 == 0
        belief.update(geometry.positions[node], geometry.rotations[node], geometry.directions, ranges, hit)
        if ig:
            belief.ig_nodes(np.arange(min(n, 4)))
    if ig:
        belief.ig(geometry.positions[:1], geometry.rotations[:1])
        _WARMED.add(key)


def prepared_node_rays(geometry, belief_spec) -> None:
    """Build here the pose graph's rays (`harness.belief.node_rays`) a policy process's
    belief walks, as the belief itself would (the sequences; the index where the belief
    would build one), so that every policy process forked for this world inherits them
    instead of building them anew in each episode. Rays depend on the poses, the sensor
    and the grid only, never on the world; only the current pose graph's are kept."""
    from ..belief import belief_factory, node_rays
    from ..belief.occupancy import INDEX_MIN_RAYS

    node_rays.set_shared_bytes(0)  # the current pose graph's, whatever its size; no other
    rays = belief_factory(belief_spec)(geometry).node_rays
    rays.sequences()
    if rays.n_rays >= INDEX_MIN_RAYS or geometry.grid.shape[2] == 1:
        rays.index()
