"""Memory a suite will need, estimated before any work: settings that multiply (pixels x
nodes, IG rays x nodes x voxels along a ray, grid voxels, labelled rows of a learner) are
refused with one line that names the setting and the estimate when one worker would need
more than this machine has. `limits: {check_memory: false}` turns the check off for those
who know better.

The estimates are upper bounds of the large arrays only: an instance's ranges and hit
kinds (4 + 1 bytes a ray and node; rendered all at once), the belief grid (about 16 bytes
a voxel: log-odds, palette codes, the table), the stored IG ray sequences (1 byte a voxel
crossing, about 1.7 crossings a voxel of range) and, where it is built, their inverted
index (4 more bytes a crossing), a learner's aggregated rows (8 bytes a feature; a pairwise
learner's pairs, each kept in both orders and two feature rows wide), and a forest's nodes
(64 bytes each, two a leaf)."""

from __future__ import annotations

import os

from .. import registry
from .candidates import TUNE_KEY
from ..errors import ConfigError

FEATURES_BOUND = 64      # columns of a learner's feature row, generously
CROSSINGS_PER_VOXEL = 1.7
BELIEF_BYTES_PER_VOXEL = 16


def machine_bytes() -> int:
    """This machine's physical memory."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def _gib(n: float) -> str:
    return f"{n / 2**30:.1f} GiB"


def _nodes(ds) -> tuple[int, str]:
    params = ds.params or {}
    if "poses" in params:  # a recorded sequence: its frames are the pose graph
        return int(params["poses"]), "params.poses"
    graph = ds.pose_graph
    if graph.counts is not None:
        return int(graph.counts[0] * graph.counts[1] * graph.counts[2]), "pose_graph.counts"
    return int(graph.n or 1), "pose_graph.n"


def _rays(ds) -> tuple[int, float, str]:
    """(rays a measurement, the sensor's range, the setting that sets the ray count)."""
    sensor = ds.sensor or {}
    if "downsample" in (ds.params or {}):  # TUM: 640 x 480 frames, every k-th pixel
        k = int(ds.params["downsample"])
        return (640 // k) * (480 // k), float(sensor.get("far", 4.0)), "params.downsample"
    if sensor.get("kind") == "planar_laser":
        return int(sensor.get("n_rays", 181)), float(sensor.get("max_range", 6.0)), "sensor.n_rays"
    return int(sensor.get("width", 160)) * int(sensor.get("height", 120)), float(sensor.get("far", 4.0)), \
        "sensor.width x sensor.height"


def _fusion_needs(voxel: float, far: float) -> tuple[str, int]:
    """The TSDF fusion of a recorded sequence, at least: the surface one 640 x 480 frame
    (fx, fy about 525) sees at its far range, in blocks of 8^3 voxels (8 bytes each) about
    two blocks deep, and the extracted cloud's points (24 bytes each)."""
    area = far * far * (640 / 525) * (480 / 525)
    blocks = 2 * area / (8 * voxel) ** 2
    return (f"voxel_size / 3 ({voxel:g}): the fused surface of one frame at {far:g} m",
            int(blocks * 8**3 * 8 + area / voxel**2 * 24))


def dataset_needs(ds, belief, extent=None) -> list[tuple[str, int]]:
    """(setting, bytes) of the large arrays one worker holds for one world of `ds`;
    `extent` is the world's workspace size when its generator declares one."""
    nodes, node_setting = _nodes(ds)
    rays, max_range, ray_setting = _rays(ds)
    needs = [(f"{node_setting} ({nodes}) x {ray_setting} ({rays:,} rays)", nodes * rays * 5)]
    if "fusion_frames" in (ds.params or {}):  # a recorded sequence's surface, fused at a third of voxel_size
        needs.append(_fusion_needs(ds.voxel_size / 3, max_range))
    along = CROSSINGS_PER_VOXEL * max_range / float(ds.voxel_size)
    ig_rays = int(belief.ig_rays[0] * belief.ig_rays[1]) if ds.dimension == 3 else rays
    crossings = nodes * ig_rays * along
    indexed = ds.dimension == 2 or nodes * ig_rays >= 64_000
    needs.append((f"belief.ig_rays ({ig_rays:,}) x {node_setting} ({nodes}) x range / voxel_size "
                  f"({max_range:g} / {ds.voxel_size:g})", int(crossings * (5 if indexed else 1))))
    if extent is not None:
        voxels = 1
        for axis, length in enumerate(extent):
            if not (ds.dimension == 2 and axis == 2):
                voxels *= max(1, int(length / ds.voxel_size))
        needs.append((f"voxel_size ({ds.voxel_size:g}): {voxels:,} voxels", voxels * BELIEF_BYTES_PER_VOXEL))
    return needs


def learner_needs(params: dict, nodes: int = 1, labels_all: bool = False, horizon: int | None = None,
                  rows_per_state=None) -> list[tuple[str, int]]:
    """(setting, bytes) of a learner's aggregated training rows (all iterations): per roll-in
    `q_actions` labelled actions, or each of the `nodes` where it labels every feasible one
    (`labels_all`: the one-step reward, `actions: all`); a non-stationary learner rolls in
    `rollins` per step of the `horizon` instead of per iteration. `rows_per_state(params,
    labelled)`: the learner's (rows, row width in feature rows) of one labelled state where
    they are not one row of one feature row per labelled action (the learner class's own
    `rows_per_state`: a pairwise reduction's pairs)."""
    iterations = int(params.get("iterations", 1)) if horizon is None else int(horizon)
    rollins = int(params.get("rollins", 1))
    actions = max(1, nodes if labels_all or params.get("actions") == "all" else int(params.get("q_actions", 1)))
    per_state, width = rows_per_state(params, actions) if rows_per_state is not None else (actions, 1)
    rows = iterations * rollins * per_state
    counted = f"{'T' if horizon is not None else 'iterations'} ({iterations}) x rollins ({rollins}) x " + \
        (f"nodes ({nodes})" if actions == nodes else f"q_actions ({actions})") + \
        (f" ({per_state:,} rows of {width} feature rows a state)" if (per_state, width) != (actions, 1) else "")
    needs = [(counted, rows * width * FEATURES_BOUND * 8)]
    regressor = params.get("regressor_params") or {}
    trees = regressor.get("n_estimators")
    if isinstance(trees, int):  # a forest: about two nodes a leaf, a leaf per min_samples_leaf rows
        leaves = max(1, rows // max(1, int(regressor.get("min_samples_leaf", 1))))
        needs.append((f"regressor_params.n_estimators ({trees:,}) x {leaves:,} leaves", trees * leaves * 2 * 64))
    return needs


def check_memory(resolved, extents: dict, limit: int | None = None) -> None:
    """Refuse the suite (ConfigError naming the dataset or policy, the setting and the
    estimate) when one of its needs exceeds this machine's memory."""
    limit = machine_bytes() if limit is None else limit
    belief = resolved.suite.belief
    for index, ds in enumerate(resolved.datasets):
        needs = dataset_needs(ds, belief, extents.get(ds.name))
        total = sum(b for _, b in needs)
        if total > limit:
            setting, size = max(needs, key=lambda item: item[1])
            raise ConfigError(f"datasets[{index}]", f"one world would need about {_gib(total)} of memory, this "
                                                    f"machine has {_gib(limit)}; the largest part: {setting} = "
                                                    f"{_gib(size)} (set limits: {{check_memory: false}} to run "
                                                    "anyway)")
    for index, policy in enumerate(resolved.policies):
        cls = registry.resolve("policy", policy.id)
        labels_all = getattr(cls, "target", None) == "reward"
        rows_per_state = getattr(cls, "rows_per_state", None)
        mine = [ds for ds in resolved.datasets if policy.runs_on(ds.name)] or resolved.datasets
        nodes = max(_nodes(ds)[0] for ds in mine)
        horizon = max(ds.problem.T for ds in mine) if getattr(cls, "stationary", True) is False else None
        for params in policy.params.get(TUNE_KEY) or [policy.params]:  # candidates train one after another
            if not isinstance(params, dict) or "rollins" not in params:
                continue
            for setting, size in learner_needs(params, nodes, labels_all, horizon, rows_per_state):
                if size > limit:
                    raise ConfigError(f"policies[{index}].params", f"training would need about {_gib(size)} "
                                                                   f"({setting}), this machine has {_gib(limit)} "
                                                                   "(set limits: {check_memory: false} to run anyway)")
