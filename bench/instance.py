"""Benchmark: node renders per second (3D depth camera, 160x120) on office_desk and
forest, coverage computation included; and the wall time of the quickstart suite from an
empty cache. Prints its figures.

    .venv/bin/python bench/instance.py [--skip-quickstart]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.spec.config import DatasetSpec  # noqa: E402

from harness.spec.suite import resolve_dataset  # noqa: E402
from harness.sensing.instance import make_pose_graph, make_scene, make_sensor, render_instance  # noqa: E402


def renders_per_second(world: str, seeds=range(3)) -> tuple[float, float]:
    """(renders/s of the sensor alone, nodes/s of the whole instance build)."""
    dataset = resolve_dataset(DatasetSpec(name="bench", world=world, test=1,
                                          sensor={"kind": "depth_camera", "width": 160, "height": 120}), None)
    sensor = make_sensor(dataset.sensor)
    render_instance(dataset, 99)  # warm up: compiled kernels loaded, as a worker has them after its first world
    render_time = nodes = 0
    build_time = 0.0
    for seed in seeds:
        scene = make_scene(dataset, seed)
        graph = make_pose_graph(dataset.pose_graph, scene, seed)
        sensor.render(scene, graph.positions[:1], graph.rotations[:1])  # warm up
        start = time.perf_counter()
        sensor.render(scene, graph.positions, graph.rotations)  # includes loading the scene
        render_time += time.perf_counter() - start
        nodes += graph.n
        start = time.perf_counter()
        render_instance(dataset, seed)
        build_time += time.perf_counter() - start
    return nodes / render_time, nodes / build_time


def quickstart_seconds() -> float:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "harness", "run", str(ROOT / "suites" / "quickstart.yaml"),
                        "--results", tmp, "--quiet"], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-quickstart", action="store_true")
    args = parser.parse_args()
    for world in ("office_desk", "forest"):
        renders, nodes = renders_per_second(world)
        print(f"{world:12s} 3D 160x120: {renders:7.1f} renders/s (sensor only), "
              f"{nodes:7.1f} nodes/s (whole instance: scene, render, voxelize, coverage)")
    if not args.skip_quickstart:
        print(f"quickstart suite from an empty cache: {quickstart_seconds():.1f} s wall")


if __name__ == "__main__":
    main()
