"""The hallucinating oracle's prior: a *bank* of M worlds drawn from the train split (or
fresh seeds of the same generator), each rendered at the pose graph of the episode being
played, and the posterior weight of each bank world given the measurements received so
far (docs/policies.md, "The hallucinating oracle").

Likelihood of one measurement under bank world i, per ray r (observed range z_r, bank
world's range z_ir at the same node and ray, both capped at the sensor's max range):

    l_ir = (1 - floor) * exp(-(z_r - z_ir)^2 / (2 tolerance^2)) + floor

a Gaussian range error with a floor for the rays no bank world explains (an object the bank
world lacks, a different surface); log P(z | phi_i) = sum_r log l_ir, and the posterior is
the prior (uniform over the bank) times the product over measurements. `floor = 1` is a
flat likelihood: the posterior stays the prior."""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from harness import FairnessError, PoseGraph, instance_key, render_instance

CACHE_BYTES = 1 << 30  # rendered bank worlds one process keeps (least recently used dropped past that)


@dataclass(frozen=True)
class BankWorld:
    """One prior world: its generator seed and instance key (the key a test world would have)."""

    seed: int
    key: str


@dataclass(frozen=True)
class RenderedWorld:
    """A bank world as seen from one pose graph: per node the covered-voxel bitsets over its
    own target surface, the visible count F(V, phi_i), and the ranges of the likelihood's rays."""

    node_bits: np.ndarray   # (n, words) uint64
    visible_count: int
    ranges: np.ndarray      # (n, R') float32, R' = the likelihood's rays


def bank_worlds(train, size: int, source: str, seed: int, prior=None) -> tuple[BankWorld, ...]:
    """The bank: `size` worlds of the train split's indices `prior` (default all; drawn
    without replacement by `seed`, all of them when fewer), or `size` fresh seeds of its
    generator derived by name from `seed`. A world whose key is a test world's is refused
    (`FairnessError`)."""
    from harness import derive_seed, generator

    dataset = train.dataset
    if dataset is None:
        raise FairnessError("the hallucinating oracle needs the train split's dataset to render its bank")
    if source == "train":
        prior = np.arange(len(train)) if prior is None else np.asarray(list(prior), np.int64)
        chosen = np.sort(prior[generator(derive_seed(seed, "bank")).permutation(len(prior))[:size]])
        worlds = tuple(BankWorld(int(train[int(i)].seed), train[int(i)].key) for i in chosen)
    else:
        seeds = [derive_seed(seed, "bank", "fresh", i) for i in range(size)]
        worlds = tuple(BankWorld(s, instance_key(dataset, s)) for s in seeds)
    leaked = [w.key for w in worlds if w.key in train.test_keys]
    if leaked:
        raise FairnessError(f"bank worlds {leaked} are test worlds: the hallucinating oracle's prior never holds one")
    return worlds


def geometry_key(positions: np.ndarray, rotations: np.ndarray) -> str:
    """A hash of a pose graph's geometry (what a bank world's rendering depends on)."""
    digest = hashlib.sha256()
    for array in (positions, rotations):
        digest.update(np.ascontiguousarray(array, np.float64).tobytes())
    return digest.hexdigest()[:20]


def ray_subset(n_rays: int, at_most: int) -> np.ndarray:
    """The rays the likelihood compares: every ray, or `at_most` of them evenly spaced."""
    if n_rays <= at_most:
        return np.arange(n_rays)
    return np.unique(np.linspace(0, n_rays - 1, at_most).round().astype(np.int64))


_CACHE: "OrderedDict[tuple, RenderedWorld]" = OrderedDict()
_CACHED_BYTES = [0]


def _size(world: RenderedWorld) -> int:
    return world.node_bits.nbytes + world.ranges.nbytes


def rendered_rays(dataset) -> int:
    """The number of rays of the dataset's sensor."""
    from harness import make_sensor

    return len(make_sensor(dataset.sensor).directions)


def render_bank(dataset, worlds, positions, rotations, start: int, rays: np.ndarray,
                on_render=None) -> list[RenderedWorld]:
    """Each bank world rendered at the pose graph (`positions`, `rotations`), keeping the
    ranges of the rays `rays` (`ray_subset`), from this process's cache when it was rendered
    at that geometry before. `on_render(seconds)` hears the time of each world actually rendered."""
    import time

    geometry = geometry_key(positions, rotations)
    graph = PoseGraph(np.asarray(positions, float), np.asarray(rotations, float), int(start))
    out = []
    for world in worlds:
        cache_key = (world.key, geometry, rays.tobytes())
        cached = _CACHE.get(cache_key)
        if cached is None:
            started = time.perf_counter()
            instance = render_instance(dataset, world.seed, graph=graph, checked=False)
            cached = RenderedWorld(np.ascontiguousarray(instance.covered), max(instance.visible_count, 1),
                                   np.ascontiguousarray(np.asarray(instance.ranges)[:, rays], np.float32))
            _CACHE[cache_key] = cached
            _CACHED_BYTES[0] += _size(cached)
            while _CACHED_BYTES[0] > CACHE_BYTES and len(_CACHE) > 1:
                _CACHED_BYTES[0] -= _size(_CACHE.popitem(last=False)[1])
            if on_render is not None:
                on_render(time.perf_counter() - started)
        else:
            _CACHE.move_to_end(cache_key)
        out.append(cached)
    return out


def log_likelihood(observed: np.ndarray, bank_ranges: np.ndarray, tolerance: float, floor: float,
                   max_range: float) -> np.ndarray:
    """log P(z | phi_i) for each bank world: `observed` (R',) ranges, `bank_ranges` (M, R')
    the bank worlds' ranges of the same rays; -> (M,)."""
    z = np.minimum(np.asarray(observed, np.float64), max_range)
    zi = np.minimum(np.asarray(bank_ranges, np.float64), max_range)
    error = (zi - z[None, :]) / tolerance
    per_ray = (1.0 - floor) * np.exp(-0.5 * error * error) + floor
    return np.log(per_ray).sum(axis=1)


def normalised(log_weights: np.ndarray) -> np.ndarray:
    """Weights summing to 1 from unnormalised log weights (log-sum-exp)."""
    shifted = np.exp(log_weights - log_weights.max())
    return shifted / shifted.sum()
