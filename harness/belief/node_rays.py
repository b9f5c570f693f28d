"""The information-gain rays of a pose graph's nodes, and which voxels they cross. Both
depend on the nodes' poses, the ray directions and the grid (all known to the robot
before it moves), never on the world or the belief: the inverted index voxel -> rays is
built once per pose graph and kept for every later step and episode
(`shared_node_rays`, keyed by that geometry, so the worlds of a dataset whose pose graph
is the same share it), and a belief re-evaluates only the rays that cross a voxel whose
value changed."""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict

import numba
import numpy as np

from .ig_kernels import index_sequences, ray_sequences, sequence_strides

_NO_IDS = np.zeros(0, np.int32)
_SHARED: "OrderedDict[tuple, NodeRays]" = OrderedDict()
_LOCK = threading.Lock()  # the harness calls from one thread per process; a user's script may not
_SHARED_SIZE = 64  # pose graphs kept per process ...
_SHARED_BYTES = 512 * 2**20  # ... while their inverted indexes fit in this many bytes


def set_shared_bytes(limit: int) -> None:
    """This process's budget for the pose graphs' rays it keeps (a policy process, which
    plays each world once, keeps little)."""
    global _SHARED_BYTES
    _SHARED_BYTES = int(limit)


def clear() -> None:
    """Forget every pose graph's rays kept here (a benchmark's passes start equal)."""
    with _LOCK:
        _SHARED.clear()


class NodeRays:
    """Ray r = node * R + k. `index()` gives (offsets (n_voxels + 1,) int64, ray_ids int32):
    the rays crossing voxel c are `ray_ids[offsets[c]:offsets[c + 1]]`. `sequences()` gives
    every ray's voxels in walking order (`ig_kernels.ray_sequences`). Memory (`nbytes`):
    4 bytes per ray-voxel crossing for the index, 1 for the sequences (plus 16 per ray),
    each built on its first call."""

    def __init__(self, positions, rotations, directions, max_range: float, grid):
        self.positions = np.ascontiguousarray(positions, dtype=float)
        self.rotations = np.ascontiguousarray(rotations, dtype=float)
        self.directions = np.ascontiguousarray(directions, dtype=float)
        self.max_range = float(max_range)
        self.grid = grid
        self.lo = np.asarray(grid.lo, float)
        self.shape = np.asarray(grid.shape, np.int64)
        self.n_dirs = len(self.directions)
        self._index = None
        self._sequences = None
        self._building = threading.Lock()  # threads sharing this pose graph build each part once

    def __deepcopy__(self, memo) -> "NodeRays":
        return self  # fixed by the geometry once built: a copied belief shares it, as beliefs do

    def __getstate__(self) -> dict:
        """The geometry only: the sequences and index are rebuilt on first use (a pickled
        belief stays small), and a lock does not pickle."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_building", "_index", "_sequences")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state, _index=None, _sequences=None, _building=threading.Lock())

    @property
    def n_nodes(self) -> int:
        return len(self.positions)

    @property
    def n_rays(self) -> int:
        return self.n_nodes * self.n_dirs

    @property
    def indexed(self) -> bool:
        return self._index is not None

    @property
    def nbytes(self) -> int:
        parts = (self._index or ()) + (self._sequences or ())
        return sum(part.nbytes for part in parts)

    def geometry(self) -> tuple:
        """The kernels' leading arguments: origins, rotations, directions, max range, grid."""
        return (self.positions, self.rotations, self.directions, self.max_range, self.lo, self.grid.voxel_size,
                self.shape)

    def ray_ids(self, nodes: np.ndarray) -> np.ndarray:
        """The ray indices (len(nodes) * R,) of `nodes`, in node order."""
        nodes = np.asarray(nodes, np.int64)
        return (nodes[:, None] * self.n_dirs + np.arange(self.n_dirs)[None, :]).ravel()

    def index(self) -> tuple[np.ndarray, np.ndarray]:
        if self._index is None:
            sequences = self.sequences()
            with self._building:
                if self._index is None:
                    offsets = np.zeros(self.grid.size + 1, np.int64)
                    parts = numba.get_num_threads()
                    index_sequences(*sequences, parts, offsets, _NO_IDS)
                    np.cumsum(offsets, out=offsets)
                    ray_ids = np.empty(int(offsets[-1]), np.int32)
                    if len(ray_ids):
                        index_sequences(*sequences, parts, offsets, ray_ids)
                    self._index = (offsets, ray_ids)
        return self._index

    def sequences(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(offsets (n_rays + 1,) int64, first voxel (n_rays,) int64, step codes uint8,
        strides): `ig_kernels.ig_sequences`'s ray arguments."""
        if self._sequences is None:
            with self._building:
                if self._sequences is None:
                    offsets = np.zeros(self.n_rays + 1, np.int64)
                    first = np.zeros(self.n_rays, np.int64)
                    ray_sequences(*self.geometry(), offsets, first, np.zeros(0, np.uint8))
                    np.cumsum(offsets, out=offsets)
                    steps = np.zeros(max(int(offsets[-1]), 1), np.uint8)  # never empty: empty means "count"
                    ray_sequences(*self.geometry(), offsets, first, steps)
                    self._sequences = (offsets, first, steps, sequence_strides(self.shape))
        return self._sequences


def array_digest(*parts) -> bytes:
    """SHA-256 of arrays' dtypes, shapes and bytes (equal bits, equal digest): the fastest of
    hashlib's where the CPU has SHA instructions (0.3 ms for a 160 x 120 scan's end points)."""
    digest = hashlib.sha256()
    for part in parts:
        part = np.ascontiguousarray(part)
        digest.update(f"{part.dtype.str}{part.shape}".encode())
        digest.update(part.view(np.uint8).reshape(-1))
    return digest.digest()


def geometry_key(positions, rotations, directions, max_range: float, grid) -> tuple:
    """What a pose graph's `NodeRays` depend on, as a dictionary key: the grid, the max
    range, and a digest of the poses' and directions' float64 values."""
    poses = (np.asarray(part, dtype=float) for part in (positions, rotations, directions))
    return (tuple(grid.lo), float(grid.voxel_size), tuple(grid.shape), float(max_range), array_digest(*poses))


def shared_node_rays(positions, rotations, directions, max_range: float, grid) -> NodeRays:
    """The `NodeRays` of a pose graph from this process's small LRU, made if absent. It is
    found by its geometry (`geometry_key`), so every world with the same pose graph, grid
    and rays (the worlds of one dataset, usually) uses one, built once."""
    key = geometry_key(positions, rotations, directions, max_range, grid)
    with _LOCK:
        if key in _SHARED:
            _SHARED.move_to_end(key)
            return _SHARED[key]
        rays = NodeRays(positions, rotations, directions, max_range, grid)  # cheap: nothing is built yet
        _SHARED[key] = rays
        while len(_SHARED) > 1 and (len(_SHARED) > _SHARED_SIZE
                                    or sum(r.nbytes for r in _SHARED.values()) > _SHARED_BYTES):
            _SHARED.popitem(last=False)  # a roll-in over many train worlds keeps their indexes
    return rays
