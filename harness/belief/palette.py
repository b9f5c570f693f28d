"""The belief's IG table as a palette: one 2-byte code per voxel indexing the distinct
(P_o, H) rows of the table. A belief built from scans holds few distinct rows (log-odds
move in steps of l_hit and l_miss between the clamps: 177 rows after 30 office-desk
scans), so the codes of a 96 x 92 x 58 grid (1 MB) stay in a core's cache where the
float32 table (4 MB) does not; the rows are the table's own bits, so a kernel reading
through the palette reads exactly the table's values.

Codes are assigned in first-seen order by a serial pass over the changed voxels (an
open-addressing hash of each row's 64 bits), so they depend only on the belief's history.
A belief with more than `CAPACITY` distinct rows (hand-set probabilities) has no palette
(`valid` False) and is read from the table."""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

CAPACITY = 2**16 - 1  # codes are uint16, and SENTINEL is never one
SENTINEL = 2**16 - 1  # "not coded yet" (the update's parallel pass leaves new rows to a serial one)
_GOLDEN = 0x9E3779B97F4A7C15


@njit(cache=True, inline="always")
def probe(keys, slots, key):
    """(code of the row `key` or -1, its hash slot): `slots[h]` holds code + 1 of the row
    hashed to h (0: empty), a power of two slots, open addressing."""
    mask = uint64(slots.shape[0] - 1)
    h = ((key * uint64(_GOLDEN)) >> uint64(32)) & mask
    while True:
        code = slots[h] - 1
        if code < 0 or keys[code] == key:
            return code, h
        h = (h + uint64(1)) & mask


@njit(cache=True, inline="always")
def insert(keys, slots, key, n):
    """(code of `key`, entries now) with `n` entries, adding `key` if new; code -1 when
    the `keys` (capacity: its length) are full."""
    code, h = probe(keys, slots, key)
    if code >= 0:
        return code, n
    if n == keys.shape[0]:
        return -1, n
    keys[n] = key
    slots[h] = n + 1
    return n, n + 1


@njit(cache=True, nogil=True)
def _encode(rows, stamps, version, codes, keys, slots, n):
    """Code every voxel c (every one if `version` < 0, else those with `stamps[c] ==
    version`) by its table row `rows[c]` (the row's 64 bits), adding new rows to `keys`.
    Returns the number of entries, or -1 when they would exceed the capacity."""
    for c in range(rows.shape[0]):
        if version >= 0 and stamps[c] != version:
            continue
        code, n = insert(keys, slots, rows[c], n)
        if code < 0:
            return -1
        codes[c] = code
    return n


class Palette:
    """`codes` (n_voxels,) uint16 and `rows` (CAPACITY, 2) float32: voxel c's table row
    is `rows[codes[c]]`, bit for bit, while `valid`. Memory: 2 bytes per voxel and 16 per
    entry of the capacity (1 MB)."""

    def __init__(self, n_voxels: int):
        capacity = min(CAPACITY, SENTINEL)
        self.codes = np.zeros(n_voxels, np.uint16)
        self._bits = np.zeros((capacity, 2), np.uint32)  # the rows' bits (64-bit keys only while coding)
        self.rows = self._bits.view(np.float32)
        self._slots = np.zeros(1 << (2 * capacity - 1).bit_length(), np.int32)
        self.state = np.array([0, 1], np.int64)  # entries, valid: updated by `integrate_scan` too

    @property
    def size(self) -> int:
        return int(self.state[0])

    @property
    def valid(self) -> bool:
        return bool(self.state[1])

    def kernel_arguments(self) -> tuple:
        """`integrate_scan`'s palette arguments: codes, 64-bit keys, hash slots, state."""
        return self.codes, self._bits.view(np.uint64).reshape(-1), self._slots, self.state

    @property
    def nbytes(self) -> int:
        return self.codes.nbytes + self._bits.nbytes + self._slots.nbytes

    def encode(self, table: np.ndarray, stamps: np.ndarray | None = None, version: int = -1) -> None:
        """Code the voxels of `table` (n_voxels, 2) float32 stamped `version` (all: -1)."""
        if not self.valid:
            return
        if version < 0:  # every voxel again: start from an empty palette
            self._slots[:] = 0
            self.state[0] = 0
        rows = table.view(np.uint64).reshape(-1)
        stamps = np.zeros(0, np.int32) if stamps is None else stamps
        size = _encode(rows, stamps, version, self.codes, self._bits.view(np.uint64).reshape(-1), self._slots,
                       self.state[0])
        self.state[:] = (max(size, 0), size >= 0)
