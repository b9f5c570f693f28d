"""One root seed; every other seed is derived from it by *name*, never by execution
order, with `numpy.random.SeedSequence` (spawn keys from stable hashes of the names)."""

from __future__ import annotations

import hashlib

import numpy as np


def _stable_int(part: object) -> int:
    if isinstance(part, (int, np.integer)) and part >= 0:
        return int(part)
    digest = hashlib.sha256(repr(part).encode()).digest()
    return int.from_bytes(digest[:4], "little")


def derive_seed(root: int, *path: object) -> int:
    """A 63-bit seed for the unit named by `path` under the root seed."""
    sequence = np.random.SeedSequence(int(root), spawn_key=tuple(_stable_int(p) for p in path))
    return int(sequence.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def generator(seed: int) -> np.random.Generator:
    """A numpy generator from `seed` (a `derive_seed` value): the harness's only source of
    randomness, so that everything repeats from the root seed."""
    return np.random.default_rng(np.random.SeedSequence(int(seed)))
