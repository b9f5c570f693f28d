"""Benchmark the belief hot paths and print the figures:

- information-gain evaluation (all six metrics) for 300 candidate views x 432 and x 768
  rays on 64^3 and 128^3 grids, and the voxel visits per second per core;
- belief update per 160x120 depth measurement, against OctoMap's `insertPointCloud` (each
  measurement integrated once), and with all rays, first time and from the scan cache;
- the compiled kernel against the pure-numpy reference of `occlusion_aware`.

    .venv/bin/python bench/ig.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numba  # noqa: E402

from harness.belief import OccupancyBelief, subsample_directions  # noqa: E402
from harness.spec.config import DatasetSpec  # noqa: E402
from harness.spec.suite import resolve_dataset  # noqa: E402
from harness.sensing.instance import render_instance  # noqa: E402
from harness.belief import belief_factory, scans  # noqa: E402
from harness.belief.ig_kernels import N_SUMS, ig_rays  # noqa: E402
from harness.belief.node_rays import NodeRays  # noqa: E402
from harness.sensing.instance import HIT_NONE  # noqa: E402
from harness.belief.kernels_reference import occlusion_aware_numpy  # noqa: E402
from harness.sensing.posegraph import look_at  # noqa: E402
from harness.sensing.sensors import DepthCamera  # noqa: E402
from harness.sensing.voxels import Grid  # noqa: E402


def best_of(fn, repeats=7):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def desk_instance():
    dataset = resolve_dataset(DatasetSpec(name="bench", world="office_desk", test=1,
                                          sensor={"kind": "depth_camera", "width": 160, "height": 120}), None)
    return render_instance(dataset, 0)


def belief_for(instance, n: int) -> OccupancyBelief:
    """An n^3 belief over the desk workspace with the first 8 measurements integrated."""
    lo = np.array(instance.grid.lo)
    extent = (np.array(instance.grid.shape) * instance.grid.voxel_size).max()
    belief = OccupancyBelief(Grid(tuple(lo), float(extent / n), (n, n, n)))
    for node in range(8):
        belief.update(instance.positions[node], instance.rotations[node], instance.directions,
                      instance.ranges[node], instance.hit_kind[node] >= 0)
    return belief


def views(belief, count=300, seed=0):
    rng = np.random.default_rng(seed)
    lo = np.array(belief.grid.lo)
    hi = lo + np.array(belief.grid.shape) * belief.grid.voxel_size
    positions = rng.uniform(lo, hi, size=(count, 3))
    centre = (lo + hi) / 2
    rotations = np.array([look_at(p, centre + rng.normal(scale=0.2, size=3)) for p in positions])
    return positions, rotations


def main():
    threads = numba.get_num_threads()
    print(f"numba threads: {threads}")
    instance = desk_instance()
    camera = DepthCamera(width=160, height=120)
    for n in (64, 128):
        belief = belief_for(instance, n)
        positions, rotations = views(belief)
        for cols, rows in ((24, 18), (32, 24)):
            directions = subsample_directions(camera.directions, camera.shape, (cols, rows))
            belief.ig(positions[:2], rotations[:2], directions, 4.0)  # compile / load cache
            seconds = best_of(lambda: belief.ig(positions, rotations, directions, 4.0))
            rays = NodeRays(positions, rotations, directions, 4.0, belief.grid)
            per_ray = np.empty((rays.n_rays, N_SUMS))
            ig_rays(belief.ig_table, belief.palette.codes, belief.palette.rows, *rays.geometry(), 0.5, 0.0, False,
                    np.arange(rays.n_rays), np.ones(rays.n_rays, np.bool_), per_ray)
            visits = per_ray[:, 6].sum()
            print(f"IG {n}^3, 300 views x {len(directions)} rays: {seconds * 1e3:7.1f} ms, "
                  f"{visits / 1e6:5.1f} M voxel visits, {visits / seconds / threads / 1e6:6.1f} M visits/s/core")
        if n == 64:
            directions = subsample_directions(camera.directions, camera.shape, (32, 24))
            belief.spec = belief.spec.model_copy(update={"visibility_stop": 1e-3})
            stopped = best_of(lambda: belief.ig(positions, rotations, directions, 4.0))
            belief.spec = belief.spec.model_copy(update={"visibility_stop": 0.0})
            print(f"IG 64^3, 300 views x 768 rays, visibility_stop 1e-3 (not the default 0): {stopped * 1e3:7.1f} ms")
            world = np.ascontiguousarray(np.einsum("vij,rj->vri", rotations, directions).reshape(-1, 3))
            view_of_ray = np.repeat(np.arange(len(positions)), len(directions))
            args = (belief.prob, belief.known, positions, world, view_of_ray, 4.0, belief.grid.lo,
                    belief.grid.voxel_size, belief.grid.shape)
            slow = best_of(lambda: occlusion_aware_numpy(*args), repeats=2)
            fast = best_of(lambda: belief.ig(positions, rotations, directions, 4.0))
            print(f"numpy reference (occlusion_aware only), 64^3, 300 x 768: {slow * 1e3:.0f} ms; "
                  f"compiled (all six metrics) {fast * 1e3:.1f} ms: {slow / fast:.0f}x faster")
    # belief update per 160x120 measurement vs OctoMap
    res = 0.025
    lo = np.floor(np.array(instance.grid.lo) / res) * res
    grid = Grid(tuple(lo), res, tuple(int(s) + 2 for s in instance.grid.shape))
    ours, theirs, points_total = [], [], 0
    try:
        import octomap
    except ImportError:
        octomap = None
    warm = OccupancyBelief(grid)
    warm.update(instance.positions[0], instance.rotations[0], instance.directions, instance.ranges[0],
                instance.hit_kind[0] >= 0)
    belief = OccupancyBelief(grid)
    tree = octomap.OcTree(res) if octomap else None
    for node in range(instance.n_nodes):
        hit = instance.hit_kind[node] >= 0
        points = instance.hit_points(node)[hit].astype(np.float64)
        origin = instance.positions[node].astype(np.float64)
        points_total += len(points)
        start = time.perf_counter()
        belief.integrate_points(origin, points, np.ones(len(points), bool))
        ours.append(time.perf_counter() - start)
        if tree is not None:
            start = time.perf_counter()
            tree.insertPointCloud(points, origin)
            theirs.append(time.perf_counter() - start)
    print(f"belief update, 160x120 measurement ({points_total / instance.n_nodes:.0f} returns on average, "
          f"{res} m voxels): ours {np.mean(ours) * 1e3:.2f} ms", end="")
    if theirs:
        print(f", OctoMap insertPointCloud {np.mean(theirs) * 1e3:.2f} ms ({np.mean(theirs) / np.mean(ours):.1f}x)")
    else:
        print(" (octomap-python not installed)")
    figures = []
    for cached in (False, True):  # a measurement made for the first time, then one integrated before
        beliefs = iter([OccupancyBelief(grid) for _ in range(5)])

        def update():
            if not cached:
                scans.clear()
            next(beliefs).update(instance.positions[3], instance.rotations[3], instance.directions,
                                 instance.ranges[3], instance.hit_kind[3] >= 0)

        figures.append(best_of(repeats=5, fn=update))
    print(f"belief update with all 19200 rays (no-return rays free up to max range): {figures[0] * 1e3:.2f} ms; "
          f"the same measurement again (marks from the scan cache): {figures[1] * 1e3:.2f} ms")


def episode_figures():
    for name, n_rays in (("24x18", (24, 18)), ("32x24", (32, 24))):
        dataset = resolve_dataset(DatasetSpec(name="bench", world="office_desk", test=1,
                                              pose_graph={"kind": "dome", "n": 300, "radius": 1.3,
                                                          "elevation": (15, 70)}), None)
        instance = render_instance(dataset, 0)
        import harness.belief.occupancy as occupancy

        factory = occupancy.belief_factory(occupancy.BeliefSpec(ig_rays=n_rays))
        rays = factory(instance).node_rays
        start = time.perf_counter()
        sequences = sum(part.nbytes for part in rays.sequences())
        built = time.perf_counter() - start
        index = sum(part.nbytes for part in rays.index())
        incremental, fresh = _episode_with(factory, instance)
        print(f"IG inside an episode, office desk {instance.grid.shape} grid, 300 nodes x {name} rays, 30 steps: "
              f"{incremental * 1e3:.1f} ms/step incremental, {fresh * 1e3:.1f} ms/step fresh "
              f"(voxel sequences {sequences / 1e6:.0f} MB, built in {built * 1e3:.0f} ms; index {index / 1e6:.0f} MB)")


def _episode_with(factory, instance, steps: int = 30, seed: int = 0):
    order = np.random.default_rng(seed).permutation(instance.n_nodes)[: steps + 1]
    nodes = np.arange(instance.n_nodes)
    warm = factory(instance)  # compile or load every kernel before timing
    warm.update(instance.positions[0], instance.rotations[0], instance.directions, instance.ranges[0],
                instance.hit_kind[0] != HIT_NONE)
    warm.ig_nodes(nodes[:1])
    out = []
    for incremental in (True, False):
        belief = factory(instance)
        total = 0.0
        for node in order:
            belief.update(instance.positions[node], instance.rotations[node], instance.directions,
                          instance.ranges[node], instance.hit_kind[node] != HIT_NONE)
            start = time.perf_counter()
            if incremental:
                belief.ig_nodes(nodes)
            else:
                belief.ig(instance.positions, instance.rotations)
            total += time.perf_counter() - start
        out.append(total / len(order))
    return out


if __name__ == "__main__":
    main()
    episode_figures()
