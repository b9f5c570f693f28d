"""Statistics as small pure functions. `scores` is a 1-D array of final cumulative
rewards over test worlds; `curves` is (n_worlds, T + 1)."""

from __future__ import annotations

import numpy as np
from scipy.special import stdtrit  # Student's t quantile, what scipy.stats.t.ppf evaluates

SATURATED = 0.10  # headroom (best oracle minus random) below which a dataset compares nothing
MEASURES = {"final": "final cumulative reward", "auc": "coverage AUC (mean cumulative reward over steps 1..T)"}


def score(row: dict, measure: str = "final") -> float:
    """A stored episode's score: its final cumulative reward, or ("auc") the mean of its
    cumulative reward over steps 1..T (what next-best-view papers report as coverage AUC:
    it rewards gathering early)."""
    if measure == "auc" and len(row.get("cumulative", ())) > 1:
        return float(np.mean(row["cumulative"][1:]))
    return float(row["final_reward"])


def t_quantile(n: int, confidence: float) -> float:
    """The Student-t quantile of a two-sided `confidence` interval over `n` values."""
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


def bootstrap_indices(n: int, n_boot: int = 2000, seed: int = 0) -> np.ndarray:
    """(n_boot, n) resampling indices from a seeded `numpy.random.Generator`."""
    return np.random.default_rng(seed).integers(0, n, size=(n_boot, n))


def bootstrap_interval(scores: np.ndarray, confidence: float = 0.95, n_boot: int = 2000,
                       seed: int = 0, indices: np.ndarray | None = None) -> tuple[float, float]:
    """Percentile bootstrap CI of the mean. `indices` (n_boot, n) lets several score
    vectors over the same worlds share one resampling (a paired, stratified bootstrap)."""
    scores = np.asarray(scores, float)
    if len(scores) < 2:
        return float(scores.mean()), float(scores.mean())
    if indices is None or indices.shape[1] != len(scores):
        indices = bootstrap_indices(len(scores), n_boot, seed)
    means = scores[indices].mean(axis=1)
    alpha = (1 - confidence) / 2
    return float(np.quantile(means, alpha)), float(np.quantile(means, 1 - alpha))


def summarize(scores: np.ndarray, confidence: float = 0.95, method: str = "t", seed: int = 0,
              indices: np.ndarray | None = None) -> dict:
    scores = np.asarray(scores, float)
    lo, hi = (t_interval(scores, confidence) if method == "t"
              else bootstrap_interval(scores, confidence, seed=seed, indices=indices))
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
