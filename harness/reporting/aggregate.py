"""Verdicts across datasets (Agarwal et al., NeurIPS 2021, "Deep RL at the edge of the
statistical precipice"), as small pure functions on one array shape: a dataset's scores
are a (n_policies, n_worlds) matrix, its columns the test worlds every policy ran (paired
by world id), and a benchmark is a list of such matrices, one per dataset (the strata).

- normalised score of a world: (policy - random) / (oracle - random), the share of the
  headroom closed (0 = `random`, 1 = the clairvoyant oracle); undefined (NaN, left out)
  where the headroom of that world is not positive;
- mean, interquartile mean (the mean of the middle 50% of all worlds' scores, pooled over
  datasets) and optimality gap (the mean shortfall below 1) of normalised scores;
- probability of improvement P(A > B): per dataset the share of its worlds on which A
  scores more than B (a tie counts one half; paired, as every policy runs on the same
  worlds), averaged over datasets with equal weight;
- performance profile: for each threshold tau, the share of (world, dataset) normalised
  scores above tau, averaged over datasets with equal weight.

Every interval is a stratified percentile bootstrap: each draw resamples the worlds of
each dataset within that dataset (a dataset keeps its number of worlds), with the same
draw for every policy, from a generator seeded by the caller (the suite's root seed)."""

from __future__ import annotations

import numpy as np

from .stats import percentile

N_BOOT = 2000


def normalized(scores: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """(scores - low) / (high - low) per world; NaN where high - low <= 0."""
    scores, low, high = (np.asarray(a, float) for a in (scores, low, high))
    room = high - low
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(room > 0, (scores - low) / np.where(room > 0, room, 1.0), np.nan)


def iqm(values: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50% (25% cut at each end) of the finite
    values; `int(n / 4)` cut at each end, as scipy.stats.trim_mean(values, 0.25) cuts them
    (the same partition, so the same number)."""
    values = np.asarray(values, float).ravel()
    values = values[np.isfinite(values)]
    if not len(values):
        return float("nan")
    cut = int(0.25 * len(values))
    kept = np.partition(values, (cut, len(values) - cut - 1))[cut:len(values) - cut]
    return float(np.mean(kept))


def mean(values: np.ndarray) -> float:
    values = np.asarray(values, float).ravel()
    values = values[np.isfinite(values)]
    return float(values.mean()) if len(values) else float("nan")


def optimality_gap(values: np.ndarray, gamma: float = 1.0) -> float:
    """Mean of max(gamma - x, 0) over the finite values: how far below the oracle on average."""
    values = np.asarray(values, float).ravel()
    values = values[np.isfinite(values)]
    return float(np.maximum(gamma - values, 0.0).mean()) if len(values) else float("nan")


def _shares(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Share of the last axis's worlds with a > b (ties one half), over the worlds both hold."""
    valid = np.isfinite(a) & np.isfinite(b)
    wins = (valid & (a > b)) + 0.5 * (valid & (a == b))
    with np.errstate(invalid="ignore", divide="ignore"):
        return wins.sum(axis=-1) / valid.sum(axis=-1)


def improvement(a: list[np.ndarray], b: list[np.ndarray]) -> float:
    """P(A > B): per dataset the share of worlds where a > b (ties one half), averaged
    over the datasets both ran; `a`, `b` are per-dataset (n_worlds,) arrays over the same
    worlds (NaN: not run there)."""
    shares = [float(_shares(np.asarray(x, float), np.asarray(y, float))) for x, y in zip(a, b)]
    shares = [v for v in shares if np.isfinite(v)]
    return float(np.mean(shares)) if shares else float("nan")


def profile(per_dataset: list[np.ndarray], taus: np.ndarray) -> np.ndarray:
    """(len(taus),) share of normalised scores above each tau, datasets weighted equally."""
    rows = []
    for values in per_dataset:
        values = np.asarray(values, float)
        values = values[np.isfinite(values)]
        if len(values):
            rows.append((values[None, :] > np.asarray(taus, float)[:, None]).mean(axis=1))
    return np.mean(rows, axis=0) if rows else np.full(len(taus), np.nan)


def stratified_draws(sizes: list[int], n_boot: int = N_BOOT, seed: int = 0) -> list[np.ndarray]:
    """Per dataset, (n_boot, n_worlds) indices resampled within that dataset."""
    rng = np.random.default_rng(seed)
    return [rng.integers(0, n, size=(n_boot, n)) if n else np.zeros((n_boot, 0), int) for n in sizes]


def as_runs(matrix) -> list[np.ndarray]:
    """A dataset's per-policy (n_replicates, n_worlds) runs: given as such a list, or as a
    (n_policies, n_worlds) matrix (one replicate each)."""
    if isinstance(matrix, np.ndarray):
        return [row[None, :] for row in np.asarray(matrix, float)]
    return [np.asarray(r, float).reshape(-1, np.shape(r)[-1]) for r in matrix]


def replicate_draws(n_replicates: int, n_boot: int, seed: int, dataset: int, policy: int) -> np.ndarray | None:
    """(n_boot, n_replicates) draws of one policy's replicates on one dataset (a model of
    each replicate is trained per dataset: drawn independently per dataset), or None for
    one replicate."""
    if n_replicates < 2:
        return None
    return np.random.default_rng([seed, 1, dataset, policy]).integers(0, n_replicates, size=(n_boot, n_replicates))


def resampled(runs: np.ndarray, worlds: np.ndarray, replicates: np.ndarray | None) -> np.ndarray:
    """(n_boot, n_replicates * n_worlds): each draw's scores of the drawn replicates at the
    drawn worlds (rliable's runs x tasks, tasks as worlds paired across policies)."""
    if replicates is None:
        return runs[0][worlds]
    picked = runs[replicates]  # (n_boot, R, W)
    return np.take_along_axis(picked, worlds[:, None, :], axis=2).reshape(len(worlds), -1)


def _pooled(datasets: list[list[np.ndarray]], p: int, draws: list, n_boot: int, seed: int):
    """Policy p's scores pooled over datasets, replicates and worlds, and their draws."""
    pooled = np.concatenate([runs[p].ravel() for runs in datasets])
    boot = np.concatenate([resampled(runs[p], idx, replicate_draws(len(runs[p]), n_boot, seed, d, p))
                           for d, (runs, idx) in enumerate(zip(datasets, draws))], axis=1)
    return pooled, boot


def _mean_rows(rows: np.ndarray, finite: np.ndarray, count: np.ndarray) -> np.ndarray:
    return np.where(finite, rows, 0.0).sum(axis=1) / count


def _gap_rows(rows: np.ndarray, finite: np.ndarray, count: np.ndarray) -> np.ndarray:
    return np.where(finite, np.maximum(1.0 - rows, 0.0), 0.0).sum(axis=1) / count


def _iqm_rows(rows: np.ndarray, finite: np.ndarray, count: np.ndarray) -> np.ndarray:
    ordered = np.sort(np.where(finite, rows, np.inf), axis=1)  # the undefined last
    cumulative = np.concatenate([np.zeros((len(rows), 1)), np.cumsum(np.where(np.isfinite(ordered), ordered, 0.0),
                                                                     axis=1)], axis=1)
    lower = (0.25 * count).astype(int)  # as scipy.stats.trim_mean cuts
    upper = count - lower
    picked = np.arange(len(rows))
    return (cumulative[picked, upper] - cumulative[picked, lower]) / (upper - lower)


# the aggregate statistics: name -> (of a vector of normalised scores, of each row of an
# (n_boot, N) array of draws, NaNs left out); a new statistic is one entry
STATISTICS = {"mean": (mean, _mean_rows), "iqm": (iqm, _iqm_rows), "optimality_gap": (optimality_gap, _gap_rows)}


def _rows_stat(rows: np.ndarray, name: str) -> np.ndarray:
    """The statistic `name` of each row of `rows` (n_boot, N), NaNs left out."""
    finite = np.isfinite(rows)
    with np.errstate(invalid="ignore", divide="ignore"):
        return STATISTICS[name][1](rows, finite, finite.sum(axis=1))


def _interval(point: float, draws: np.ndarray, confidence: float) -> tuple[float, float, float]:
    return (point, *percentile(draws, confidence))


def aggregates(normalised: list, policies: list[str], confidence: float = 0.95,
               n_boot: int = N_BOOT, seed: int = 0) -> list[dict]:
    """Per policy: mean, IQM and optimality gap of normalised scores, each (point, lo, hi),
    over every (replicate, world) of every dataset. `normalised[d]` is dataset d's
    (n_policies, n_worlds) matrix or per-policy (n_replicates, n_worlds) list (`as_runs`)."""
    datasets = [as_runs(m) for m in normalised]
    draws = stratified_draws([runs[0].shape[1] if runs else 0 for runs in datasets], n_boot, seed)
    out = []
    for p, policy in enumerate(policies):
        pooled, boot = _pooled(datasets, p, draws, n_boot, seed)
        record = {"policy": policy, "n": int(np.isfinite(pooled).sum())}
        for name, (point, _) in STATISTICS.items():
            record[name] = _interval(point(pooled), _rows_stat(boot, name), confidence)
        out.append(record)
    return out


def _pair_shares(a: np.ndarray, b: np.ndarray):
    """(wins, valid): per (replicate of a, replicate of b, world), a > b (ties one half),
    and whether both ran the world."""
    a, b = a[:, None, :], b[None, :, :]
    valid = np.isfinite(a) & np.isfinite(b)
    return (valid & (a > b)) + 0.5 * (valid & (a == b)), valid


def _dataset_share(a: np.ndarray, b: np.ndarray, worlds: np.ndarray, draws_a, draws_b) -> np.ndarray:
    """(n_boot,) share of a > b on one dataset under the draws: worlds shared, each
    policy's replicates its own."""
    if draws_a is None and draws_b is None:
        return _shares(a[0][worlds], b[0][worlds])
    wins, valid = _pair_shares(a, b)
    count = lambda draws, n: (np.ones((len(worlds), 1)) if draws is None  # noqa: E731
                              else np.apply_along_axis(np.bincount, 1, draws, minlength=n).astype(float))
    ca, cb = count(draws_a, len(a)), count(draws_b, len(b))
    won = np.einsum("bi,ijw,bj->bw", ca, wins, cb)
    held = np.einsum("bi,ijw,bj->bw", ca, valid.astype(float), cb)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.take_along_axis(won, worlds, 1).sum(axis=1) / np.take_along_axis(held, worlds, 1).sum(axis=1)


def improvements(raw: list, policies: list[str], confidence: float = 0.95, n_boot: int = N_BOOT,
                 seed: int = 0) -> list[dict]:
    """P(A > B) with its interval for every ordered pair of distinct policies, from the
    raw (not normalised) per-dataset scores (`aggregates`' shapes). On a dataset it is the
    share of (world, replicate of A, replicate of B) with A ahead on that world (ties one
    half): paired by world, every replicate against every replicate."""
    datasets = [as_runs(m) for m in raw]
    draws = stratified_draws([runs[0].shape[1] if runs else 0 for runs in datasets], n_boot, seed)
    out = []
    for i, a in enumerate(policies):
        for j, b in enumerate(policies):
            if i == j:
                continue
            points = []
            for runs in datasets:
                wins, valid = _pair_shares(runs[i], runs[j])
                if valid.any():
                    points.append(float(wins.sum() / valid.sum()))
            point = float(np.mean(points)) if points else float("nan")
            shares = np.array([_dataset_share(runs[i], runs[j], idx,
                                              replicate_draws(len(runs[i]), n_boot, seed, d, i),
                                              replicate_draws(len(runs[j]), n_boot, seed, d, j))
                               for d, (runs, idx) in enumerate(zip(datasets, draws)) if runs[i].shape[1]])
            with np.errstate(invalid="ignore"):
                boot = np.nanmean(shares, axis=0) if len(shares) else np.full(n_boot, np.nan)
            value, lo, hi = _interval(point, boot, confidence)
            out.append({"a": a, "b": b, "probability": value, "ci_lo": lo, "ci_hi": hi})
    return out


def profiles(normalised: list, policies: list[str], taus: np.ndarray, confidence: float = 0.95,
             n_boot: int = N_BOOT, seed: int = 0) -> dict:
    """{policy: (curve, lo, hi)}: each a (len(taus),) array; the band is the bootstrap interval."""
    datasets = [as_runs(m) for m in normalised]
    draws = stratified_draws([runs[0].shape[1] if runs else 0 for runs in datasets], n_boot, seed)
    taus = np.asarray(taus, float)
    alpha = (1 - confidence) / 2
    out = {}
    for p, policy in enumerate(policies):
        curve = profile([runs[p].ravel() for runs in datasets], taus)
        per_dataset = []
        for d, (runs, idx) in enumerate(zip(datasets, draws)):
            values = resampled(runs[p], idx, replicate_draws(len(runs[p]), n_boot, seed, d, p))
            finite = np.isfinite(values).sum(axis=1)
            if not finite.any():
                continue
            above = (values[:, :, None] > taus[None, None, :]).sum(axis=1)  # NaN compares False
            with np.errstate(invalid="ignore", divide="ignore"):
                per_dataset.append(above / finite[:, None])
        boot = np.nanmean(per_dataset, axis=0) if per_dataset else np.full((n_boot, len(taus)), np.nan)
        out[policy] = (curve, np.nanquantile(boot, alpha, axis=0), np.nanquantile(boot, 1 - alpha, axis=0))
    return out


def holm(p_values) -> np.ndarray:
    """Holm's step-down adjusted p-values (the family: all of `p_values`; NaN stays NaN)."""
    p = np.asarray(p_values, float)
    adjusted = np.full(len(p), np.nan)
    finite = np.flatnonzero(np.isfinite(p))
    order = finite[np.argsort(p[finite], kind="stable")]
    m, running = len(order), 0.0
    for rank, index in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[index]))
        adjusted[index] = running
    return adjusted
