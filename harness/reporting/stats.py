"""Statistics as small pure functions over the measures of `harness.spec.measures`. A policy's scores on one dataset
are `runs`: an (n_replicates, n_worlds) array over the dataset's test worlds, NaN where
an episode is missing; an untrained policy has one replicate. Every interval of a report
is a percentile interval (`percentile`) of bootstrap draws, or a Student-t interval over
worlds where the suite asks for one (`ci: t`) and the policy has one replicate."""

from __future__ import annotations

import numpy as np

from ..spec.measures import MEASURES, Measure, describe, score  # noqa: F401 (the statistics' home names them too)

SATURATED = 0.10  # headroom (best oracle minus random) below which a dataset compares nothing
N_BOOT = 2000


def t_quantile(n: int, confidence: float) -> float:
    """The Student-t quantile of a two-sided `confidence` interval over `n` values."""
    from scipy.special import stdtrit  # what scipy.stats.t.ppf evaluates; imported here: the CLI reads MEASURES

    return float(stdtrit(n - 1, 0.5 + confidence / 2))


def t_interval(scores: np.ndarray, confidence: float = 0.95) -> tuple[float, float]:
    """Student-t confidence interval of the mean; a single score gives [x, x]."""
    scores = np.asarray(scores, float)
    mean = float(scores.mean())
    if len(scores) < 2:
        return mean, mean
    sem = float(scores.std(ddof=1) / np.sqrt(len(scores)))
    half = t_quantile(len(scores), confidence) * sem
    return mean - half, mean + half


def percentile(draws: np.ndarray, confidence: float = 0.95) -> tuple[float, float]:
    """The percentile interval of bootstrap `draws` (their finite values; NaN if none):
    the one interval every bootstrap of the report ends in."""
    draws = np.asarray(draws, float)
    draws = draws[np.isfinite(draws)]
    if not len(draws):
        return float("nan"), float("nan")
    alpha = (1 - confidence) / 2
    return float(np.quantile(draws, alpha)), float(np.quantile(draws, 1 - alpha))


def bootstrap_indices(n: int, n_boot: int = N_BOOT, seed: int = 0) -> np.ndarray:
    """(n_boot, n) resampling indices from a seeded `numpy.random.Generator`: the draws of
    world positions (shared by every policy on a dataset) or of one policy's replicates."""
    return np.random.default_rng(seed).integers(0, n, size=(n_boot, n))


def replicate_means(runs: np.ndarray, replicates: np.ndarray | None = None) -> np.ndarray:
    """Per world, the mean over replicates of `runs` (R, W): (1, W) undrawn, or (n_boot, W)
    under `replicates` (n_boot, R) draws of replicate positions; NaN where no drawn replicate
    ran the world."""
    runs = np.asarray(runs, float)
    if len(runs) == 1:
        return runs[:1]
    finite = np.isfinite(runs)
    if replicates is None:
        weights = np.ones((1, len(runs)))
    else:  # how often each replicate was drawn
        weights = np.zeros((len(replicates), len(runs)))
        np.add.at(weights, (np.arange(len(replicates))[:, None], replicates), 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (weights @ np.where(finite, runs, 0.0)) / (weights @ finite)


def drawn(runs: np.ndarray, worlds: np.ndarray, replicates: np.ndarray | None = None) -> np.ndarray:
    """(n_boot, W) each draw's per-world replicate mean at its drawn world positions
    `worlds` (n_boot, W): the two-level resampling (worlds paired across policies by the
    shared `worlds`, replicates by the policy's own `replicates`)."""
    per_world = replicate_means(runs, replicates)
    if len(per_world) == 1:
        return per_world[0][worlds]
    return np.take_along_axis(per_world, worlds, axis=1)


def nan_means(values: np.ndarray) -> np.ndarray:
    """Each row's mean over its finite values (draws without one left out)."""
    present = ~np.isnan(values)
    if present.all():
        return values.mean(axis=1)
    counts = present.sum(axis=1)
    return np.nansum(values, axis=1)[counts > 0] / counts[counts > 0]


def summarize(scores: np.ndarray, confidence: float = 0.95, method: str = "t", seed: int = 0,
              indices: np.ndarray | None = None) -> dict:
    """n, mean, median and CI of one vector of scores (t, or a percentile bootstrap of the
    mean under `indices` or draws seeded by `seed`)."""
    scores = np.asarray(scores, float)
    if method == "t" or len(scores) < 2:
        lo, hi = t_interval(scores, confidence)
    else:
        if indices is None or indices.shape[1] != len(scores):
            indices = bootstrap_indices(len(scores), seed=seed)
        lo, hi = percentile(scores[indices].mean(axis=1), confidence)
    return {"n": len(scores), "mean": float(scores.mean()), "median": float(np.median(scores)),
            "ci_lo": lo, "ci_hi": hi}


def curve_band(curves: np.ndarray, confidence: float = 0.95):
    """Per-step mean and t-interval band of cumulative-reward curves: three (T + 1,) arrays."""
    curves = np.asarray(curves, float)
    mean = curves.mean(axis=0)
    if len(curves) < 2:
        return mean, mean.copy(), mean.copy()
    sem = curves.std(axis=0, ddof=1) / np.sqrt(len(curves))
    half = t_quantile(len(curves), confidence) * sem
    return mean, mean - half, mean + half


def paired_difference(scores: dict, reference: dict, confidence: float = 0.95) -> dict:
    """Mean and Student-t CI of `scores[w] - reference[w]` over the worlds `w` both hold
    (paired by world id, never by position)."""
    worlds = sorted(set(scores) & set(reference))
    differences = np.array([scores[w] - reference[w] for w in worlds], float)
    if not len(differences):
        return {"n": 0, "mean": float("nan"), "ci_lo": float("nan"), "ci_hi": float("nan")}
    lo, hi = t_interval(differences, confidence)
    return {"n": len(differences), "mean": float(differences.mean()), "ci_lo": lo, "ci_hi": hi}
