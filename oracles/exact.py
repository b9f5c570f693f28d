"""Exact solver for tiny instances (tests only): the best coverage over every ordered path
of at most `steps` unvisited nodes from the current node within the budget."""

from __future__ import annotations

import itertools

import numpy as np

from harness import popcount


def exact_best(node_bits: np.ndarray, covered: np.ndarray, distances: np.ndarray, current: int,
               candidates, budget: float | None, steps: int) -> tuple[int, tuple[int, ...]]:
    """(newly covered voxels, path) of the optimum; brute force, so keep it tiny."""
    base = int(popcount(covered))
    best, best_path = 0, ()
    candidates = list(candidates)
    for length in range(1, min(steps, len(candidates)) + 1):
        for path in itertools.permutations(candidates, length):
            if budget is not None:
                nodes = (current, *path)
                if sum(distances[a, b] for a, b in zip(nodes, nodes[1:])) > budget + 1e-9:
                    continue
            union = np.bitwise_or.reduce(node_bits[list(path)], axis=0) | covered
            gain = int(popcount(union)) - base
            if gain > best:
                best, best_path = gain, path
    return best, best_path
