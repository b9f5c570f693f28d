"""`oracle_greedy` is the greedy of the true coverage function: equal to a naive set-union
greedy, and within (1 - 1/e) of the brute-force optimum on tiny instances."""

import itertools

import numpy as np
import pytest

from harness.spec.config import ProblemSpec
from harness.episode import run_episode
from harness.contracts.problem import Problem
from harness.sensing.voxels import unpack_bits
from oracles.greedy import GreedyOracle
from tests.conftest import instance_2d


def _tiny(seed, world="parallel_lines", n=9):
    return instance_2d(world, n, seed, n_rays=91)


def _sets(instance):
    bits = unpack_bits(instance.covered, instance.n_surface)
    return [set(np.flatnonzero(row)) for row in bits]


def naive_greedy(sets, start, steps):
    covered, path = set(sets[start]), [start]
    for _ in range(steps):
        gains = [(len(s - covered), -v) for v, s in enumerate(sets) if v not in path]
        if not gains:
            break
        _, neg_v = max(gains)
        path.append(-neg_v)
        covered |= sets[-neg_v]
    return path, len(covered)


def brute_force(sets, start, steps):
    others = [v for v in range(len(sets)) if v != start]
    best = 0
    for combo in itertools.combinations(others, min(steps, len(others))):
        best = max(best, len(set(sets[start]).union(*(sets[v] for v in combo))))
    return best


@pytest.mark.parametrize("world", ["parallel_lines", "blocks"])
@pytest.mark.parametrize("seed", range(4))
def test_greedy_matches_naive_and_bound(world, seed):
    instance = _tiny(seed, world)
    T = 3
    result = run_episode(GreedyOracle(), instance, Problem(ProblemSpec(kind="known_unc", T=T), instance.distances), 0)
    sets = _sets(instance)
    path, count = naive_greedy(sets, instance.start, T)
    assert result.nodes == path
    visible = instance.visible_count
    assert result.final_reward == pytest.approx(count / visible)
    optimum = brute_force(sets, instance.start, T)
    # the start node is given to both: the bound holds for the gain beyond it
    start_count = len(sets[instance.start])
    assert count - start_count >= (1 - 1 / np.e) * (optimum - start_count) - 1e-9
    assert count <= optimum
