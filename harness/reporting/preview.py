"""Pictures of a world: its bodies (targets coloured, clutter grey), the pose graph
(nodes, view directions, start node) and optionally what a set of nodes has covered."""

from __future__ import annotations

from pathlib import Path

import numpy as np


MAX_DRAWN_FACES = 30_000  # a building-scale mesh is thinned to this many faces for drawing


def _faces(mesh, lo=None, hi=None):
    """The mesh's triangles (F, 3, 3); with a box `[lo, hi]` only those whose centroid is in
    it (a large scene drawn around its workspace), thinned to MAX_DRAWN_FACES."""
    faces = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    if lo is not None:
        centroid = faces.mean(axis=1)
        faces = faces[np.all((centroid >= lo) & (centroid <= hi), axis=1)]
    if len(faces) > MAX_DRAWN_FACES:
        faces = faces[np.linspace(0, len(faces) - 1, MAX_DRAWN_FACES).astype(int)]
    return faces


def _slice_segments(mesh, height: float) -> np.ndarray:
    """(m, 2, 2) xy segments where the plane z = height cuts the mesh."""
    import trimesh

    segments = trimesh.intersections.mesh_plane(mesh, plane_normal=[0, 0, 1], plane_origin=[0, 0, height])
    return np.asarray(segments)[:, :, :2].reshape(-1, 2, 2)


def draw_scene_3d(ax, scene, graph=None, arrow=0.15, alpha=0.9):
    """Bodies and pose graph on a 3D axes; returns the axes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    lo, hi = np.asarray(scene.workspace_lo), np.asarray(scene.workspace_hi)
    margin = 0.1 * (hi - lo)
    for body in scene.bodies:
        faces = _faces(body.mesh(), lo - margin, hi + margin) if body.shape == "mesh" else _faces(body.mesh())
        colour = body.color if body.role != "support" else (0.6, 0.5, 0.4, 0.35)
        ax.add_collection3d(Poly3DCollection(faces, facecolor=colour, edgecolor=(0, 0, 0, 0.08),
                                             linewidths=0.2, alpha=alpha if body.role != "support" else 0.35))
    if graph is not None:
        _draw_nodes_3d(ax, graph, arrow)
    lo, hi = np.asarray(scene.workspace_lo), np.asarray(scene.workspace_hi)
    if graph is not None:
        lo = np.minimum(lo, graph.positions.min(0))
        hi = np.maximum(hi, graph.positions.max(0))
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(0.0, centre[2] - half), centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    return ax


def _draw_nodes_3d(ax, graph, arrow):
    forward = -graph.rotations[:, :, 2]
    ax.scatter(*graph.positions.T, s=8, c="k", depthshade=False)
    ends = graph.positions + forward * arrow
    for a, b in zip(graph.positions, ends):
        ax.plot(*np.stack([a, b]).T, c="k", lw=0.6)
    ax.scatter(*graph.positions[graph.start], s=60, c="red", marker="*", depthshade=False, label="start")


def draw_scene_top(ax, scene, graph=None, arrow=0.3):
    """Top view: body footprints (a mesh body: its slice by the sensor plane) and pose
    graph; returns the axes."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Polygon

    for body in sorted(scene.bodies, key=lambda b: b.role != "support"):
        mesh = body.mesh()
        if body.shape == "mesh":
            segments = _slice_segments(mesh, scene.plane_height)
            ax.add_collection(LineCollection(segments, colors=[body.color], linewidths=1.5))
            continue
        points = np.asarray(mesh.vertices)[:, :2]
        from scipy.spatial import ConvexHull

        hull = points[ConvexHull(points).vertices]
        colour = body.color if body.role != "support" else (0.6, 0.5, 0.4, 0.25)
        ax.add_patch(Polygon(hull, closed=True, facecolor=colour, edgecolor="k", lw=0.3))
    if graph is not None:
        forward = -graph.rotations[:, :, 2]
        ax.quiver(graph.positions[:, 0], graph.positions[:, 1], forward[:, 0], forward[:, 1],
                  angles="xy", scale_units="xy", scale=1 / arrow, width=0.003, color="k")
        ax.scatter(graph.positions[:, 0], graph.positions[:, 1], s=6, c="k")
        ax.scatter(*graph.positions[graph.start, :2], s=80, c="red", marker="*", zorder=5)
    ax.set_xlim(scene.workspace_lo[0], scene.workspace_hi[0])
    ax.set_ylim(scene.workspace_lo[1], scene.workspace_hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def preview_figure(instance, title: str = ""):
    """A figure of one instance: perspective (3D) or top view (2D), plus the surface
    voxels every node can see (green) and those no node sees (red)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..sensing.voxels import unpack_bits

    scene = instance.scene()
    graph = instance.pose_graph()
    seen = unpack_bits(np.bitwise_or.reduce(instance.covered, axis=0), instance.n_surface)[0]
    centres = instance.grid.centres(instance.surface)
    if instance.dimension == 3:
        fig = plt.figure(figsize=(11, 5))
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        draw_scene_3d(ax, scene, graph, arrow=0.12 * max(np.ptp(graph.positions, 0).max(), 1.0) / 2)
        ax.set_title("scene and pose graph")
        trajectory = instance.scene_json.get("trajectory")
        if trajectory:  # a recorded world: its fused cloud, camera path and chosen frames
            path = np.asarray(trajectory, float)
            ax.plot(*path.T, c="tab:blue", lw=0.8, label="recorded trajectory")
            ax.scatter(*centres.T, s=1, c="0.45", depthshade=False, label="fused surface (voxels)")
            ax.legend(loc="upper left", fontsize=8)
            ax.set_title("recording: fused cloud, trajectory, pose graph")
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        ax2.scatter(*centres[seen].T, s=2, c="tab:green", label=f"seen by some node ({seen.sum()})")
        ax2.scatter(*centres[~seen].T, s=2, c="tab:red", label=f"seen by none ({(~seen).sum()})")
        lo, hi = centres.min(0), centres.max(0)
        c, h = (lo + hi) / 2, max((hi - lo).max() / 2, 0.1)
        ax2.set_xlim(c[0] - h, c[0] + h)
        ax2.set_ylim(c[1] - h, c[1] + h)
        ax2.set_zlim(c[2] - h, c[2] + h)
        ax2.set_box_aspect((1, 1, 1))
        ax2.legend(loc="upper left", fontsize=8)
        ax2.set_title("target surface voxels")
    else:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 5))
        draw_scene_top(ax, scene, graph)
        ax.set_title("scene (2D) and pose graph")
        draw_scene_top(ax2, scene, None)
        ax2.scatter(centres[seen, 0], centres[seen, 1], s=3, c="tab:green", label="seen by some node")
        ax2.scatter(centres[~seen, 0], centres[~seen, 1], s=3, c="tab:red", label="seen by none")
        ax2.legend(loc="upper right", fontsize=8)
        ax2.set_title("target surface voxels")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def preview_suite(suite_file: str, seed: int, output: str | None) -> list[Path]:
    """One picture per dataset of a suite file: its test world `seed` (the world the suite
    evaluates), into the folder `output` (default preview_<suite>/); returns the paths."""
    from ..errors import ConfigError
    from ..running.planning import worlds
    from ..sensing.instance import build_instance
    from ..spec.suite import load_suite
    from .figures import save_figure

    resolved = load_suite(suite_file)
    folder = Path(output or f"preview_{resolved.suite.name}")
    if folder.exists() and not folder.is_dir():
        raise ConfigError("-o", "is a file; with a suite file give a folder", str(folder))
    for dataset in resolved.datasets:
        if seed >= dataset.test:
            raise ConfigError("--seed", f"dataset {dataset.name!r} has {dataset.test} test worlds", seed)
    folder.mkdir(parents=True, exist_ok=True)
    test, paths = worlds(resolved, "test"), []
    for d_index, dataset in enumerate(resolved.datasets):
        slot = next(w for w in test if w.dataset_index == d_index and w.index == seed)
        instance = build_instance(dataset, slot.seed)
        fig = preview_figure(instance, f"{resolved.suite.name} / {dataset.name}: test world {seed} "
                                       f"({dataset.world}, {dataset.dimension}D), {instance.n_nodes} nodes, "
                                       f"{instance.n_surface} target surface voxels")
        paths.append(folder / f"{dataset.name}.png")
        save_figure(fig, paths[-1])  # atomic
    return paths
