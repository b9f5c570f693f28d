"""Benchmark rendering of the mesh worlds and print the figures: node renders per second
at 160x120 with PyBullet (TinyRenderer) and Open3D (Embree ray casting), scene loaded,
on desk_objects, mesh_file (the Stanford bunny, 902 triangles, and a 100,800-triangle
bumpy sphere written to a temporary PLY) and monastery (124,688 triangles, drawn
two-sided in PyBullet because it is not watertight). Target: Open3D >= 5x
PyBullet on the heavy meshes.

    .venv/bin/python bench/meshes.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.spec.config import DatasetSpec  # noqa: E402
from harness.sensing.instance import make_pose_graph, make_scene, make_sensor  # noqa: E402
from harness.sensing.sensors import prepare_scene  # noqa: E402
from harness.spec.suite import resolve_dataset  # noqa: E402

SEEDS = 3


def heavy_mesh(folder: Path) -> Path:
    """A 101,120-triangle sphere with radial bumps (deterministic), as PLY."""
    import trimesh

    mesh = trimesh.creation.uv_sphere(radius=1.0, count=[160, 160])
    v = mesh.vertices
    bumps = 1.0 + 0.08 * np.sin(7 * v[:, 0]) * np.sin(5 * v[:, 1]) * np.sin(9 * v[:, 2])
    mesh = trimesh.Trimesh(v * bumps[:, None], mesh.faces, process=False)
    path = folder / "bumpy_sphere.ply"
    mesh.export(path)
    return path


def renders_per_second(backend: str, world: str, params: dict) -> tuple[float, int]:
    """(nodes rendered per second with the scene loaded, triangles in the scene)."""
    dataset = resolve_dataset(DatasetSpec(name="b", world=world, test=1, params=params,
                                          sensor={"kind": "depth_camera", "width": 160, "height": 120,
                                                  "backend": backend}), None)
    sensor = make_sensor(dataset.sensor)
    nodes, seconds, triangles = 0, 0.0, 0
    for seed in range(SEEDS):
        scene = make_scene(dataset, seed)
        graph = make_pose_graph(dataset.pose_graph, scene, seed)
        triangles = max(triangles, sum(len(b.mesh().faces) for b in scene.bodies))
        prepared = prepare_scene(scene, backend)
        sensor.render_prepared(prepared, graph.positions[:1], graph.rotations[:1])  # warm up
        start = time.perf_counter()
        sensor.render_prepared(prepared, graph.positions, graph.rotations)
        seconds += time.perf_counter() - start
        prepared.close()
        nodes += graph.n
    return nodes / seconds, triangles


def main() -> None:
    import pybullet_data

    with tempfile.TemporaryDirectory() as tmp:
        cases = [("desk_objects", "desk_objects", {}),
                 ("mesh_file: bunny", "mesh_file", {"path": str(Path(pybullet_data.getDataPath()) / "bunny.obj")}),
                 ("mesh_file: 100k triangles", "mesh_file", {"path": str(heavy_mesh(Path(tmp)))}),
                 ("monastery", "monastery", {})]
        print("node renders/s at 160x120, scene loaded (PyBullet TinyRenderer vs Open3D ray casting):")
        for label, world, params in cases:
            pybullet, triangles = renders_per_second("pybullet", world, params)
            open3d, _ = renders_per_second("open3d", world, params)
            print(f"  {label:<26} {triangles:>8,} triangles: PyBullet {pybullet:7.1f}, Open3D {open3d:7.1f} "
                  f"({open3d / pybullet:5.1f}x)")


if __name__ == "__main__":
    main()
