"""Benchmark the harness at scale and print the figures:

- episodes per second for a fixed suite (2D blocks, information-gain heuristics, 30 test
  worlds x 4 policies, instances already cached) with `local` 1 worker, `local` 2
  workers and `dask` 2 workers (executor start-up excluded);
- node renders per second at 160x120 for the PyBullet and Open3D backends;
- the fig3 2D suite's episodes (its untrained policies on `--worlds` test worlds of each
  dataset, instances cached) on the local pool of 2 workers against a Dask scheduler and
  2 workers that do not see the results folder (each in a bubblewrap mount namespace where
  it is an empty tmpfs, where bubblewrap runs), and the bytes each worker received.

    .venv/bin/python bench/scale.py [--cluster-only] [--worlds 20]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.running import planning, runner  # noqa: E402
from harness.spec.config import DatasetSpec, Suite  # noqa: E402
from harness.spec.suite import resolve_dataset, resolve_suite  # noqa: E402
from harness.running.executors import LocalExecutor  # noqa: E402
from harness.sensing.instance import make_pose_graph, make_scene, make_sensor  # noqa: E402
from harness.sensing.sensors import prepare_scene  # noqa: E402
from harness.running.context import RunContext  # noqa: E402
from harness.running.store import Store  # noqa: E402

WARM = 8
SUITE = {
    "name": "scale", "seed": 3,
    "problem": {"kind": "hidden_unc", "T": 12},
    "datasets": [{"name": "blocks_2d", "world": "blocks", "dimension": 2, "test": 30,
                  "pose_graph": {"kind": "uniform", "n": 120, "look": "random",
                                 "lo": [-4, -4, 0.5], "hi": [4, 4, 0.5]}}],
    "policies": [{"id": "average_entropy"}, {"id": "rear_side_voxel"}, {"id": "occlusion_aware"},
                 {"id": "unobserved_voxel"}],
    "report": {"snapshots": []},
}


def timed_episodes(resolved, executor, cache_dir: Path) -> tuple[float, int, dict]:
    """(wall seconds, episodes, bytes each worker received) of the episodes after the first
    WARM: every worker warmed first (imports, compiled kernels), its start-up excluded."""
    units = planning.plan(resolved)
    with tempfile.TemporaryDirectory() as tmp:
        store = Store(Path(tmp), resolved.suite.name)
        with executor as ex:
            run = RunContext(resolved, Path(tmp), cache_dir, ex, store)
            runner.execute(units[:WARM], run)
            start = time.perf_counter()
            runner.execute(units[WARM:], run)
            seconds = time.perf_counter() - start
            received = ex.received() if hasattr(ex, "received") else {}
        store.close()
    return seconds, len(units) - WARM, received


def episodes_per_second(resolved, executor, cache_dir: Path) -> float:
    seconds, n, _ = timed_episodes(resolved, executor, cache_dir)
    return n / seconds


def renders_per_second(backend: str, world: str) -> float:
    """Nodes rendered per second, the scene already loaded (as for every world's nodes)."""
    dataset = resolve_dataset(DatasetSpec(name="b", world=world, test=1,
                                          sensor={"kind": "depth_camera", "width": 160, "height": 120,
                                                  "backend": backend}), None)
    sensor = make_sensor(dataset.sensor)
    total_nodes, total_time = 0, 0.0
    for seed in range(4):
        scene = make_scene(dataset, seed)
        graph = make_pose_graph(dataset.pose_graph, scene, seed)
        prepared = prepare_scene(scene, backend)
        sensor.render_prepared(prepared, graph.positions[:1], graph.rotations[:1])  # warm up
        start = time.perf_counter()
        sensor.render_prepared(prepared, graph.positions, graph.rotations)  # all nodes in one call
        total_time += time.perf_counter() - start
        prepared.close()
        total_nodes += graph.n
    return total_nodes / total_time


def fig3_episodes(worlds: int):
    """The fig3 2D suite with `worlds` test worlds per dataset and its untrained policies."""
    import yaml

    from harness.contracts.learner import is_learner
    from harness import registry

    data = yaml.safe_load((ROOT / "suites" / "paper" / "fig3_2d.yaml").read_text())
    data["datasets"] = [dict(d, test=worlds, train=0) for d in data["datasets"]]
    data["policies"] = [p for p in data["policies"] if not is_learner(registry.resolve("policy", p["id"]))]
    data["report"] = {"snapshots": []}
    return resolve_suite(Suite(**data))


def cluster_row(worlds: int) -> None:
    from bench.loopback_cluster import Cluster
    from harness.containment.bwrap import bwrap_status
    from harness.running.dask_executor import DaskExecutor

    resolved = fig3_episodes(worlds)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cache_dir = tmp / "results" / ".cache" / "instances"
        with LocalExecutor(2) as ex:
            runner.render(runner.missing_worlds(planning.plan(resolved), cache_dir), resolved, ex, cache_dir)
        local, n, _ = timed_episodes(resolved, LocalExecutor(2), cache_dir)
        hidden = tmp / "results" if bwrap_status()[0] else None
        with Cluster(tmp, hidden) as cluster:
            remote, _, received = timed_episodes(resolved, DaskExecutor(address=cluster.address), cache_dir)
    where = "hidden from the workers" if hidden else "not hidden: bubblewrap cannot run here"
    print(f"fig3 2D suite's episodes ({n} episodes: {worlds} test worlds x 2 datasets x "
          f"{len(resolved.policies)} untrained policies, T=30, |A|=300):")
    print(f"  local pool, 2 workers:                         {local:6.1f} s")
    print(f"  dask scheduler + 2 workers, no shared folder:  {remote:6.1f} s ({remote / local:.2f}x; results folder "
          f"{where})")
    for address, got in received.items():
        print(f"    {address} received {got['bytes'] / 1e6:.1f} MB in {got['entries']} entries")


def main() -> None:
    if "--cluster-only" not in sys.argv:
        scale_rows()
    worlds = int(sys.argv[sys.argv.index("--worlds") + 1]) if "--worlds" in sys.argv else 20
    cluster_row(worlds)


def scale_rows() -> None:
    resolved = resolve_suite(Suite(**SUITE))
    with tempfile.TemporaryDirectory() as cache:
        cache_dir = Path(cache)
        with LocalExecutor(2) as ex:  # render the instances once
            runner.render(runner.missing_worlds(planning.plan(resolved), cache_dir), resolved, ex, cache_dir)
        one = episodes_per_second(resolved, LocalExecutor(1), cache_dir)
        import numba

        numba.set_num_threads(1)
        one_single = episodes_per_second(resolved, LocalExecutor(1), cache_dir)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        two = episodes_per_second(resolved, LocalExecutor(2), cache_dir)
        from harness.running.dask_executor import DaskExecutor

        dask = episodes_per_second(resolved, DaskExecutor(2), cache_dir)
    units = len(planning.plan(resolved)) - WARM
    print(f"episodes/s ({units} episodes, T=12, |A|=120, 2D):")
    print(f"  local 1 worker, kernels on 1 thread:  {one_single:6.2f}")
    print(f"  local 1 worker, kernels on 2 threads: {one:6.2f}  (the default with one worker)")
    print(f"  local 2 workers, 1 kernel thread each: {two:6.2f}  ({two / one_single:.2f}x the 1-thread worker, "
          f"{two / one:.2f}x the 2-thread one)")
    print(f"  dask 2 workers, 1 kernel thread each:  {dask:6.2f}  ({dask / one_single:.2f}x, {dask / one:.2f}x)")
    for world in ("office_desk", "forest"):
        pybullet = renders_per_second("pybullet", world)
        open3d = renders_per_second("open3d", world)
        print(f"node renders/s at 160x120 ({world}, scene loaded): PyBullet {pybullet:.0f}, "
              f"Open3D {open3d:.0f} ({open3d / pybullet:.1f}x)")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
