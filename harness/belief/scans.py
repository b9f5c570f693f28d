"""The voxels a measurement marks (free along its rays, occupied at its returns), kept per
process by the measurement's content, so integrating the same measurement again skips the
ray traversal: every policy run on a world scans its start node, and a learner's roll-ins
revisit the nodes of its training worlds (half the scans of `bench/learners.py`'s
training repeat one made before). The marks depend only on the ray origin, the end points,
which rays returned, and the grid, never on the belief, so a reused measurement updates
the belief exactly as a fresh traversal does (the same update pass reads the same marks).

Memory: 2 bits per voxel per measurement (128 KB on the 96 x 92 x 58 desk grid), in an LRU
of at most `CACHE_BYTES`. A measurement whose traversal costs less than keying and
packing it (fewer than `MIN_CROSSINGS` voxel crossings: planar scans, small images) is
not kept. The marks are world content, so a process that runs policies in isolation
(`harness.running.isolation`) calls `clear` at each episode's start: an isolated
policy's process then holds marks of its own measurements only."""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np

from .kernels import mark_scan, pack_marks, unpack_marks
from .node_rays import array_digest

CACHE_BYTES = 128 * 2**20
# A measurement whose rays cross fewer voxel boundaries than this (counted as the rays' L1
# lengths in voxels, an upper bound) is traversed every time: keying and packing it (0.3-0.4
# ms on the desk grid) would cost about as much as its traversal. By that count a 160 x 120
# desk scan with every ray (no-return rays to max range) crosses 3.6-4.1 million, its 4,880
# returns alone 0.3-0.5 million (`bench/ig.py`'s two update figures).
MIN_CROSSINGS = 500_000
_CACHE: "OrderedDict[bytes, np.ndarray]" = OrderedDict()
_LOCK = threading.Lock()  # a worker may run episodes in threads (a Dask worker with several)
_stored = 0


def set_cache_bytes(limit: int) -> None:
    """This process's budget for cached scan marks (see the module text)."""
    global CACHE_BYTES
    CACHE_BYTES = int(limit)


def measurement_key(origin: np.ndarray, ends: np.ndarray, hit: np.ndarray, lo: np.ndarray, size: float,
                    shape: np.ndarray) -> bytes:
    """A digest of everything the marks depend on (equal bits, equal key)."""
    return array_digest(origin, ends, hit, lo, np.float64(size), shape)


def mark(scan_mark: np.ndarray, origin, ends, hit, lo, size, shape) -> None:
    """`kernels.mark_scan` into `scan_mark` (all zero), from the cache when this
    measurement was marked before on this grid (measurements of at least `MIN_CROSSINGS`
    voxel boundaries, as the rays' L1 lengths count them, are kept)."""
    # plain (writable) copies: an episode's arrays are read-only, a policy process's are not,
    # and numba would compile the kernel once for each
    origin, hit = np.array(origin, np.float64), np.array(hit, np.bool_)
    if np.abs(ends - origin).sum() < MIN_CROSSINGS * size:
        mark_scan(scan_mark, origin, ends, hit, lo, size, shape)
        return
    key = measurement_key(origin, ends, hit, lo, size, shape)
    packed = _cached(key)
    if packed is not None:
        unpack_marks(packed, scan_mark)
        return
    mark_scan(scan_mark, origin, ends, hit, lo, size, shape)
    _keep(key, scan_mark)


def _cached(key: bytes) -> np.ndarray | None:
    with _LOCK:
        packed = _CACHE.get(key)
        if packed is not None:
            _CACHE.move_to_end(key)
        return packed


def _keep(key: bytes, scan_mark: np.ndarray) -> np.ndarray:
    """`scan_mark` packed and kept under `key` (the least recently used dropped past the budget)."""
    global _stored
    packed = np.empty((len(scan_mark) + 3) // 4, np.uint8)
    pack_marks(scan_mark, packed)
    with _LOCK:
        if key not in _CACHE and packed.nbytes <= CACHE_BYTES:
            _CACHE[key] = packed
            _stored += packed.nbytes
        while _stored > CACHE_BYTES:
            _stored -= _CACHE.popitem(last=False)[1].nbytes
    return packed


_SCRATCH: dict = {}  # voxel count -> a marking buffer of this process (`packed_marks`)


def packed_marks(origin, ends, hit, lo, size, shape) -> np.ndarray | None:
    """A measurement's marks packed (`kernels.pack_marks`), from this process's cache, else
    traversed and kept: what a process that integrates the measurement elsewhere (a
    policy's, `harness.running.isolation`) is sent, so the traversal is made once per world
    here. None for a measurement too small to be worth it (as `mark` counts)."""
    origin, hit = np.array(origin, np.float64), np.array(hit, np.bool_)
    ends = np.ascontiguousarray(ends, dtype=float)
    if np.abs(ends - origin).sum() < MIN_CROSSINGS * size:
        return None
    key = measurement_key(origin, ends, hit, lo, size, shape)
    packed = _cached(key)
    if packed is not None:
        return packed
    n = int(np.prod(shape))
    scan_mark = _SCRATCH.setdefault(n, np.zeros(n, np.int8))
    mark_scan(scan_mark, origin, ends, hit, lo, size, shape)
    packed = _keep(key, scan_mark)
    scan_mark[:] = 0
    return packed


def clear() -> None:
    """Forget every measurement's marks."""
    global _stored
    with _LOCK:
        _CACHE.clear()
        _stored = 0


def cached() -> int:
    """How many measurements' marks are kept."""
    return len(_CACHE)
