"""Snapshots: for one test world of a dataset, what each policy has covered — and what
its belief holds — after chosen steps (the paper's Fig. 3e/f). Replayed from the stored
node sequences on the cached instance; nothing is re-planned."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..belief import OccupancyBelief
from ..spec.config import BeliefSpec
from ..sensing.instance import HIT_NONE, Instance, build_instance
from ..sensing.voxels import popcount, unpack_bits


def snapshot_steps(requested: list[int] | None, horizon: int) -> list[int]:
    if requested is None:
        return sorted({1, max(1, (horizon + 1) // 2), horizon})
    return sorted({min(max(0, s), horizon) for s in requested})


def replay(instance: Instance, nodes: list[int], steps: list[int], belief_spec: BeliefSpec | None):
    """For each step s: (covered mask over surface voxels, coverage share, belief) after
    visiting nodes[: s + 1]."""
    out = []
    belief = OccupancyBelief(instance.grid, belief_spec)
    integrated = 0
    for step in steps:
        upto = min(step, len(nodes) - 1) + 1
        while integrated < upto:
            node = nodes[integrated]
            belief.update(instance.positions[node], instance.rotations[node], instance.directions,
                          instance.ranges[node], instance.hit_kind[node] != HIT_NONE)
            integrated += 1
        bits = np.bitwise_or.reduce(instance.covered[nodes[:upto]], axis=0)
        share = int(popcount(bits)) / max(instance.visible_count, 1)
        out.append((unpack_bits(bits, instance.n_surface)[0], share,
                    (belief.prob.copy(), belief.known.copy())))
    return out


def _panels_2d(ax, instance, panels):
    """Every 2D panel in the one axes `ax`, side by side in the world's own units: `panels`
    holds (row, column, covered, belief, path, title, colour). One axes for all panels,
    not one each: the panels' images, points and paths are drawn in a fraction of the
    time 28 axes take to set up and draw."""
    from matplotlib.patches import Rectangle

    grid = instance.grid
    width, height = grid.shape[0] * grid.voxel_size, grid.shape[1] * grid.voxel_size
    gap, title_room = 0.06 * width, 0.14 * height
    rows = 1 + max(row for row, *_ in panels)
    cols = 1 + max(col for _, col, *_ in panels)
    centres = grid.centres(instance.surface)[:, :2] - np.asarray(grid.lo[:2])
    dots = {False: [], True: []}
    stars = []
    for row, col, covered, (prob, known), path, title, colour in panels:
        x0, y0 = col * (width + gap), (rows - 1 - row) * (height + title_room)
        extent = (x0, x0 + width, y0, y0 + height)
        image = np.where(known, prob, 0.5).reshape(grid.shape)[:, :, 0].T
        unknown = (~known).reshape(grid.shape)[:, :, 0].T
        ax.imshow(1 - image, origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
        ax.imshow(np.where(unknown, 1.0, np.nan), origin="lower", extent=extent, cmap="Blues", vmin=0, vmax=3,
                  alpha=0.5, interpolation="nearest")
        shifted = centres + (x0, y0)
        dots[False].append(shifted[~covered])
        dots[True].append(shifted[covered])
        frame = ax.add_patch(Rectangle((x0, y0), width, height, fill=False, lw=0.8, ec="black", zorder=5))
        points = instance.positions[path][:, :2] - np.asarray(grid.lo[:2]) + (x0, y0)
        ax.plot(points[:, 0], points[:, 1], "-o", c="tab:orange", ms=2.5, lw=0.8, zorder=4)[0].set_clip_path(frame)
        stars.append(points[0])
        ax.text(x0 + width / 2, y0 + height + 0.03 * height, title, ha="center", va="bottom", fontsize=8,
                color=colour)
    for covered, colour in ((False, "tab:red"), (True, "tab:green")):
        points = np.concatenate(dots[covered])
        ax.scatter(points[:, 0], points[:, 1], s=2, c=colour, lw=0, zorder=3)
    stars = np.array(stars)
    ax.plot(stars[:, 0], stars[:, 1], "*", c="red", ms=8, ls="none", zorder=6)
    ax.set_xlim(-0.01 * width, cols * (width + gap) - gap + 0.01 * width)
    ax.set_ylim(-0.01 * height, rows * (height + title_room))
    ax.set_aspect("equal")
    ax.set_axis_off()


def _panel_3d(ax, instance, covered, belief, path, box):
    prob, known = belief
    centres = instance.grid.centres(instance.surface)
    ax.scatter(*centres[~covered].T, s=5, c="tab:red", alpha=0.5, depthshade=False, lw=0)
    ax.scatter(*centres[covered].T, s=5, c="tab:green", depthshade=False, lw=0)
    occupied = np.flatnonzero(known & (prob > 0.5))
    if len(occupied):
        ax.scatter(*instance.grid.centres(occupied).T, s=0.3, c="k", alpha=0.06, depthshade=False)
    points = instance.positions[path]
    ax.plot(*points.T, "-o", c="tab:orange", ms=2.5, lw=0.8)
    ax.plot(*points[0][:, None], "*", c="red", ms=8)
    for setter, lo, hi in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), *box):
        setter(lo, hi)
    ax.set_box_aspect(tuple(box[1] - box[0]))  # metres equal on every axis
    ax.xaxis.pane.set_alpha(0.3)
    ax.yaxis.pane.set_alpha(0.3)
    ax.zaxis.pane.set_alpha(0.3)
    ax.set_xticks([])  # no ticks at all: the panes give the depth (ticks cost most of a 3D panel's drawing)
    ax.set_yticks([])
    ax.set_zticks([])


def _box_3d(instance: Instance, runs: dict) -> tuple[np.ndarray, np.ndarray]:
    """The same box in every panel: the target's voxels and the nodes the shown runs visit
    (not the whole pose graph, which would leave the scene a speck), with a margin."""
    centres = instance.grid.centres(instance.surface)
    visited = instance.positions[sorted({int(n) for nodes in runs.values() for n in nodes})]
    points = np.concatenate([centres, visited]) if len(centres) else visited
    lo, hi = points.min(0), points.max(0)
    margin = 0.05 * (hi - lo).max()
    return lo - margin, hi + margin


def snapshot_figure(instance: Instance, runs: dict[str, list[int]], steps: list[int],
                    belief_spec: BeliefSpec | None, title: str = "", styles: dict | None = None):
    """Rows: policies; columns: steps. `runs` maps policy label -> node sequence."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, cols = len(runs), len(steps)
    three_d = instance.dimension == 3
    box = _box_3d(instance, runs) if three_d else None
    fig = plt.figure(figsize=(2.6 * cols, 2.6 * rows + 0.8))
    panels = []
    for r, (label, nodes) in enumerate(runs.items()):
        for c, (step, (covered, share, belief)) in enumerate(zip(steps, replay(instance, nodes, steps, belief_spec))):
            path = nodes[: min(step, len(nodes) - 1) + 1]
            caption = f"{label}  t={step}  F={share:.2f}"
            colour = styles[label].color if styles else "black"
            if three_d:
                ax = fig.add_subplot(rows, cols, r * cols + c + 1, projection="3d")
                _panel_3d(ax, instance, covered, belief, path, box)
                ax.set_title(caption, fontsize=8, color=colour)
            else:
                panels.append((r, c, covered, belief, path, caption, colour))
    if panels:
        ax = fig.add_subplot(1, 1, 1)
        ax.set_anchor("N")  # below the titles, whatever room the panels leave
        _panels_2d(ax, instance, panels)
    legend = ("green: covered target voxels, " + ("red: not yet; black: occupied in the belief"
                                                  if three_d else "red: not yet; belief: black occupied, "
                                                                  "white free, blue unknown")
              + "; orange: path, star: start")
    # fixed margins in inches, not tight_layout (which measures every panel, 3D ones dearly):
    # the two title lines, then the first row's panel titles
    height = fig.get_figheight()
    fig.suptitle(f"{title}\n{legend}", fontsize=9, y=1 - 0.08 / height, va="top")
    top = 1 - (0.75 if three_d else 0.45) / height  # a 2D figure's panel titles are inside its one axes
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.1 / height, top=top, wspace=0.08, hspace=0.35 / 2.3)
    return fig


def snapshot_job(resolved, d_index: int, units: list, by_unit: dict, cache_dir: Path) -> tuple | None:
    """The arguments of `snapshot_png` for dataset `d_index` (every policy on its first test
    world), or None where snapshots are off or no policy is stored there."""
    if resolved.suite.report.snapshots == []:
        return None
    dataset = resolved.datasets[d_index]
    first = [u for u in units if u.dataset_index == d_index and u.world_index == 0 and u.unit_id in by_unit]
    if not first:
        return None
    runs = {u.policy: by_unit[u.unit_id]["nodes"] for u in sorted(first, key=lambda u: u.policy_index)}
    steps = snapshot_steps(resolved.suite.report.snapshots, dataset.problem.T)
    seed = "sealed" if resolved.suite.sealed else f"seed {first[0].world_seed}"
    title = f"{dataset.name}: test world 0 ({seed})"
    return dataset, first[0].world_seed, str(cache_dir), runs, steps, resolved.suite.belief, title


def snapshot_png(dataset, world_seed: int, cache_dir: str, runs: dict, steps: list, belief_spec, title: str,
                 styles: dict | None = None) -> bytes:
    """`snapshots_<dataset>.png`'s bytes, replayed on the cached instance."""
    import matplotlib.pyplot as plt

    from .figures import figure_png

    instance = build_instance(dataset, world_seed, Path(cache_dir))
    fig = snapshot_figure(instance, runs, steps, belief_spec, title, styles)
    try:
        return figure_png(fig, tight=False)  # laid out with fixed margins: drawn once
    finally:
        plt.close(fig)
