"""The occupancy belief `psi_t`: a dense log-odds grid over the workspace, updated from
each measurement by exact voxel traversal; and the information-gain metrics of candidate
views on it. This is all a non-clairvoyant policy knows of the world."""

from __future__ import annotations

import numpy as np

from ..spec.config import BeliefSpec
from .ig_kernels import N_SUMS, ig_rays, ig_sequences, mark_dirty, reduce_views
from .metrics import dilate, metric, plugin_names, ray_kernel, reduce_extras
from .kernels import METRICS, integrate_marks, unpack_marks
from .node_rays import NodeRays, shared_node_rays
from . import palette
from .palette import Palette
from . import scans
from ..sensing.voxels import Grid



# The inverted index (incremental IG) is built for 2D grids (a planar scan changes a few
# voxels, so few rays need walking again) and for 3D pose graphs with at least this many
# rays (a depth scan changes thousands of voxels, which most rays of a small graph cross).
# Measured at commit 91e5c73 (2026-12-14) on the project's 2-core VM, office desk, learned
# episodes (bench/learners.py's settings): 50 nodes x
# 432 rays, T = 10: 0.30 s with the index, 0.23 s without; 100 x 432, T = 20 and 150 x
# 432, T = 30: equal; 300 x 432, T = 30: 1.52 s with, 1.87 s without.
INDEX_MIN_RAYS = 64_000
_NO_CODES = np.zeros(0, np.uint16)  # `ig_rays` reads the table

def logit(p: float) -> float:
    return float(np.log(p / (1.0 - p)))


def entropy(p: np.ndarray) -> np.ndarray:
    """Binary entropy in nats, 0 at p in {0, 1}."""
    p = np.asarray(p, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -p * np.log(p) - (1.0 - p) * np.log1p(-p)
    return np.where((p > 0.0) & (p < 1.0), h, 0.0)


# a process's fresh (table, palette) per (voxels, prior, palette capacity), copied for each new belief: made
# afresh they cost a 3D desk grid 45 ms per episode (the entropy of every voxel, its coding)
_PRIORS: dict = {}
_PRIORS_KEPT = 4


def _prior_table(belief: "OccupancyBelief") -> tuple[np.ndarray, Palette]:
    """A copy of the IG table and palette of a new `belief` (every voxel unknown, at the
    prior): the same arrays `_refresh_table` and `Palette` make, made once."""
    size = belief.grid.size
    key = (size, float(belief.spec.prior), palette.CAPACITY)
    if key not in _PRIORS:
        belief.ig_table = np.empty((size, 2), np.float32)
        belief._refresh_table(slice(None))
        _PRIORS[key] = (belief.ig_table, Palette(belief.ig_table))
        while len(_PRIORS) > _PRIORS_KEPT:
            _PRIORS.pop(next(iter(_PRIORS)))
    table, coded = _PRIORS[key]
    return table.copy(), coded.copy()


def scan_ends(position, rotation, directions, ranges) -> np.ndarray:
    """The world points (R, 3) where a scan's rays `directions` (R, 3, in the sensor frame of
    the pose `position`, `rotation`) end after `ranges` (R,) metres."""
    return np.asarray(position, float) + (np.asarray(directions, float) @ np.asarray(rotation).T) \
        * np.asarray(ranges, float)[:, None]


def subsample_directions(directions: np.ndarray, image_shape: tuple, ig_rays: tuple[int, int]) -> np.ndarray:
    """An evenly spread subset of the sensor's rays: a `ig_rays` = (cols, rows) grid of an
    image sensor's pixels, or `cols * rows` rays (at most all) of a 1-D scanner."""
    if len(image_shape) == 2:
        height, width = image_shape
        cols = np.unique(np.round(np.linspace(0, width - 1, min(ig_rays[0], width))).astype(int))
        rows = np.unique(np.round(np.linspace(0, height - 1, min(ig_rays[1], height))).astype(int))
        return directions[(rows[:, None] * width + cols[None, :]).ravel()]
    count = min(len(directions), ig_rays[0] * ig_rays[1])
    return directions[np.unique(np.round(np.linspace(0, len(directions) - 1, count)).astype(int))]


class OccupancyBelief:
    """Log-odds occupancy over `grid` (flat arrays, linear voxel index). A voxel never
    touched by a ray is *unknown* (`known` False) and keeps the prior. `version` counts
    the scans; `stamps[c]` is the version that last changed voxel c. With `node_rays` (the
    candidate views of a pose graph), `ig_nodes` re-walks only the rays that cross a voxel
    changed since they were last evaluated."""

    def __init__(self, grid: Grid, spec: BeliefSpec | None = None, ig_directions: np.ndarray | None = None,
                 ig_max_range: float = 5.0, node_rays: NodeRays | None = None):
        self.grid = grid
        self.spec = spec or BeliefSpec()
        size = grid.size
        self.log_odds = np.full(size, logit(self.spec.prior))
        self.prob = np.full(size, self.spec.prior)
        self.known = np.zeros(size, bool)
        # (signed P_o, H) for the IG kernel, and the table as codes for the pose-graph kernel:
        # the prior's, the same for every belief of this size and prior, made once per process
        self.ig_table, self.palette = _prior_table(self)
        self._scan_mark = np.zeros(size, np.int8)
        self._lo = np.asarray(grid.lo, float)
        self._shape = np.asarray(grid.shape, np.int64)
        self.ig_directions = ig_directions
        self.ig_max_range = float(self.spec.ig_max_range or ig_max_range)
        self.l_hit, self.l_miss = logit(self.spec.p_hit), logit(self.spec.p_miss)
        self.l_min, self.l_max = logit(self.spec.clamp[0]), logit(self.spec.clamp[1])
        self.version = 0
        self.stamps = np.zeros(size, np.int32)
        self.node_rays = node_rays
        self._sums = self._dirty = None  # per node ray: the last sums, whether a voxel changed since
        self._checked = 0  # the version up to which changes are flagged in `_dirty`
        self._ig_calls = 0
        self._extras: tuple[str, ...] = ()  # plug-in metrics summed in the same walk
        self._reach = 0  # how far around its voxels a plug-in metric reads

    def update(self, position, rotation, directions, ranges, hit) -> int:
        """Integrate one scan: rays `directions` (R, 3) in the sensor frame of the pose
        (`position`, `rotation`), `ranges` (R,) metres, `hit` (R,) bool. Returns voxels updated."""
        return self.integrate_points(position, scan_ends(position, rotation, directions, ranges),
                                     np.asarray(hit, bool))

    def integrate_points(self, origin, ends: np.ndarray, hit: np.ndarray) -> int:
        """Integrate rays from `origin` to world points `ends` (R, 3); `hit` marks returns."""
        self.version += 1
        self.mark(origin, ends, hit)
        return self._integrate_marked()

    def integrate_packed(self, packed: np.ndarray) -> int:
        """Integrate one scan from its packed marks (`scans.packed_marks`): the same update
        as `update` with the scan they were made from. Returns voxels updated."""
        self.version += 1
        unpack_marks(packed, self._scan_mark)
        return self._integrate_marked()

    def _integrate_marked(self) -> int:
        return integrate_marks(self.log_odds, self.prob, self.ig_table, self.known, self._scan_mark, self.stamps,
                               self.version, self.l_hit, self.l_miss, self.l_min, self.l_max,
                               *self.palette.kernel_arguments(self.ig_table))

    def mark(self, origin, ends: np.ndarray, hit: np.ndarray) -> None:
        """The voxels the rays from `origin` to `ends` mark (free along them, occupied at the
        returns `hit`), into the buffer `integrate_points` then reads and clears; called on
        its own (the warm-up), it compiles or loads the marking kernel and changes nothing."""
        scans.mark(self._scan_mark, np.asarray(origin, float), np.ascontiguousarray(ends, dtype=float),
                   np.ascontiguousarray(hit, dtype=np.bool_), self._lo, self.grid.voxel_size, self._shape)

    @property
    def entropy(self) -> np.ndarray:
        """H(P_o) per voxel (nats)."""
        return self.ig_table[:, 1].astype(float)

    def _refresh_table(self, cells) -> None:
        self.ig_table[cells, 0] = np.where(self.known[cells], self.prob[cells], -self.prob[cells])
        self.ig_table[cells, 1] = entropy(self.prob[cells])

    def set_probabilities(self, prob: np.ndarray, known: np.ndarray) -> None:
        """Overwrite the belief (for tests and hand-built grids)."""
        self.prob[:] = prob
        self.known[:] = known
        self.log_odds[:] = np.log(self.prob / (1.0 - self.prob))
        self._refresh_table(slice(None))
        self.palette = Palette(self.ig_table)
        self.version += 1
        self.stamps[:] = self.version

    @property
    def occupied(self) -> np.ndarray:
        return self.known & (self.prob > self.spec.occupied_above)

    @property
    def free(self) -> np.ndarray:
        return self.known & (self.prob < 0.5)

    def ig(self, positions: np.ndarray, rotations: np.ndarray, directions: np.ndarray | None = None,
           max_range: float | None = None) -> np.ndarray:
        """Information-gain metrics (V, 6), columns `kernels.METRICS`, for candidate views
        at `positions` (V, 3) with `rotations` (V, 3, 3), evaluated afresh."""
        directions = self.ig_directions if directions is None else directions
        max_range = self.ig_max_range if max_range is None else max_range
        views = NodeRays(positions, rotations, directions, max_range, self.grid)
        return self._evaluate(views, np.arange(views.n_nodes), np.empty((views.n_rays, N_SUMS)),
                              np.ones(views.n_rays, np.bool_))

    def ig_nodes(self, nodes: np.ndarray) -> np.ndarray:
        """`ig` of pose-graph nodes (V, 6). Rays that cross no voxel changed since their
        last evaluation on this belief keep their sums, which equal a fresh evaluation."""
        if self.node_rays is None:
            raise ValueError("this belief has no pose-graph rays (make it with belief_factory)")
        rays = self.node_rays
        if self._sums is None:
            self._sums = np.empty((rays.n_rays, N_SUMS + len(self._extras)))
            self._dirty = np.ones(rays.n_rays, np.bool_)
        self._ig_calls += 1
        if self.version > self._checked:
            # a belief asked once (a labelled roll-in state) does not pay for the index, nor
            # does a small 3D pose graph (walking all its rays again is as fast)
            if rays.indexed or (self._ig_calls > 1 and (rays.n_rays >= INDEX_MIN_RAYS or self.grid.shape[2] == 1)):
                offsets, ray_ids = rays.index()
                changed = np.flatnonzero(self.stamps > self._checked)
                if self._reach:  # a plug-in reads around its voxel: a change reaches the rays nearby
                    changed = dilate(changed, self.grid.shape, self._reach)
                mark_dirty(changed, offsets, ray_ids, self._dirty, len(ray_ids) // 4)
            else:
                self._dirty[:] = True
            self._checked = self.version
        return self._evaluate(rays, np.asarray(nodes, np.int64), self._sums, self._dirty, sequences=True)

    def metric_values(self, nodes: np.ndarray, names) -> np.ndarray:
        """(V, len(names)) values of the metrics `names` (built-in or plug-in ids) for the
        pose-graph `nodes`. Plug-in metrics join the built-in walk over the rays: asking
        for a new one re-walks every ray once, with all of them."""
        new = plugin_names([n for n in names if n not in self._extras])  # resolved once, not per step
        if new:
            self._extras += new
            plugins = [metric(n) for n in self._extras]
            self._reach = max(m.reach for m in plugins)
            self._means = np.array([m.reduce == "mean" for m in plugins], np.bool_)
            self._sums = None  # every ray is walked again, now with the new metrics
        nodes = np.asarray(nodes, np.int64)
        builtin = self.ig_nodes(nodes)
        extra = reduce_extras(self._sums, nodes, self.node_rays.n_dirs, self._means) if self._extras else None
        columns = [builtin[:, METRICS.index(n)] if n in METRICS else extra[:, self._extras.index(n)]
                   for n in names]
        return np.column_stack(columns) if columns else np.zeros((len(nodes), 0))

    def _evaluate(self, views: NodeRays, nodes: np.ndarray, sums: np.ndarray, dirty: np.ndarray,
                  sequences: bool = False):
        """Walk the dirty rays of `nodes` into `sums`: along the pose graph's stored voxel
        sequences through the palette (`sequences`), else voxel by voxel (fresh views,
        plug-in metrics), through the palette or, for a belief without one, the table.
        Same sums."""
        settings = (self.spec.occupied_above, self.spec.visibility_stop, self.spec.rpg_ig, views.ray_ids(nodes))
        codes = self.palette.codes if self.palette.valid else _NO_CODES
        if sums.shape[1] > N_SUMS:
            ray_kernel(self._extras)(self.ig_table, codes, self.palette.rows, *views.geometry(), *settings, dirty,
                                     sums)
        elif sequences and self.palette.valid:
            ig_sequences(self.palette.codes, self.palette.rows, *views.sequences(), *settings, dirty, sums)
        else:
            ig_rays(self.ig_table, codes, self.palette.rows, *views.geometry(), *settings, dirty, sums)
        return reduce_views(sums, nodes, views.n_dirs)


def belief_factory(spec: BeliefSpec | None):
    """A function making a fresh belief for an instance's grid and sensor geometry. It keeps
    only the grid and ray geometry (known to the robot a priori), never the instance."""
    spec = spec or BeliefSpec()

    def make(instance) -> OccupancyBelief:
        directions = subsample_directions(np.array(instance.directions), tuple(instance.image_shape), spec.ig_rays)
        max_range = float(spec.ig_max_range or instance.max_range)
        rays = shared_node_rays(instance.positions, instance.rotations, directions, max_range, instance.grid)
        return OccupancyBelief(instance.grid, spec, directions, instance.max_range, rays)

    return make

