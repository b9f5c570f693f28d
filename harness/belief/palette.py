"""The belief's IG table as a palette: one 2-byte code per voxel indexing the distinct
(P_o, H) rows of the table. A belief built from scans holds few distinct rows (log-odds
move in steps of l_hit and l_miss between the clamps: 177 rows after 30 office-desk
scans), so the codes of a 96 x 92 x 58 grid (1 MB) stay in a core's cache where the
float32 table (4 MB) does not; the rows are the table's own bits, so a kernel reading
through the palette reads exactly the table's values.

Codes (an open-addressing hash of each row's 64 bits) are assigned in voxel order when
the palette is made, then by `integrate_marks`, which adds each scan's new rows serially
in block and first-seen order: they depend only on the belief's history, not on threads.
A belief with more than `CAPACITY` distinct rows (hand-set probabilities) has no palette
(`valid` False) and is read from the table."""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

CAPACITY = 2**16 - 1  # codes are uint16, and SENTINEL is never one
SENTINEL = 2**16 - 1  # "not coded yet" (the update's parallel pass leaves new rows to a serial one)
_GOLDEN = 0x9E3779B97F4A7C15


@njit(cache=True)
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


@njit(cache=True)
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
def _encode(rows, codes, keys, slots):
    """Code every voxel c by its table row `rows[c]` (the row's 64 bits) into an empty
    palette. Returns the number of entries, or -1 when they would exceed the capacity."""
    n = 0
    for c in range(rows.shape[0]):
        code, n = insert(keys, slots, rows[c], n)
        if code < 0:
            return -1
        codes[c] = code
    return n


class Palette:
    """The palette of `table` (n_voxels, 2) float32: `codes` (n_voxels,) uint16 and `rows`
    (CAPACITY, 2) float32, voxel c's table row is `rows[codes[c]]`, bit for bit, while
    `valid`; `integrate_marks` keeps it so as it changes the table. Memory: 2 bytes per
    voxel and 16 per entry of the capacity (1 MB)."""

    def __init__(self, table: np.ndarray):
        capacity = min(CAPACITY, SENTINEL)
        self.codes = np.zeros(len(table), np.uint16)
        self._bits = np.zeros((capacity, 2), np.uint32)  # the rows' bits (64-bit keys only while coding)
        self._slots = np.zeros(1 << (2 * capacity - 1).bit_length(), np.int32)
        size = _encode(_row_keys(table), self.codes, _row_keys(self._bits), self._slots)
        self.state = np.array([max(size, 0), size >= 0], np.int64)  # entries, valid (integrate_marks updates it)

    def copy(self) -> "Palette":
        """An independent palette of the same codes and rows."""
        other = object.__new__(Palette)
        other.codes, other._bits, other._slots, other.state = (self.codes.copy(), self._bits.copy(),
                                                               self._slots.copy(), self.state.copy())
        return other

    @property
    def rows(self) -> np.ndarray:
        """The (P_o, H) rows, float32: a view of the bits the update writes (made on each
        access, so a copied or unpickled palette never reads a stale copy of them)."""
        return self._bits.view(np.float32)

    @property
    def size(self) -> int:
        return int(self.state[0])

    @property
    def valid(self) -> bool:
        return bool(self.state[1])

    def kernel_arguments(self, table: np.ndarray) -> tuple:
        """`integrate_marks`'s palette arguments for the belief's `table`: its rows as 64-bit
        keys, the codes, the palette's keys, hash slots and state."""
        return _row_keys(table), self.codes, _row_keys(self._bits), self._slots, self.state

    @property
    def nbytes(self) -> int:
        return self.codes.nbytes + self._bits.nbytes + self._slots.nbytes


def _row_keys(pairs: np.ndarray) -> np.ndarray:
    """(n, 2) 4-byte values viewed as n 64-bit keys (no copy)."""
    return pairs.view(np.uint64).reshape(-1)
