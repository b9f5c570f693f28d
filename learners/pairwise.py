"""Learning to rank by a pairwise reduction (`label: pairwise`): the regressor learns, for
two actions i and j of one state, which of them the oracle values more, and a state's
actions are ranked by how many of the others each one beats (Borda's count, the reduction
of ranking to pairwise classification of Balcan et al., "Robust reductions from ranking to
classification", 2008).

A pair's row is `[x_i - x_j, (x_i + x_j) / 2]`: the difference, which changes sign when
the two are swapped, beside their mean, which does not (the state and the pair's level).
Its target is `sign(Q_i - Q_j)` and its weight `|Q_i - Q_j|`, so a pair whose order costs
more weighs more and a tie (weight 0) is left out: the cost-sensitive form of the
reduction. Each pair is given in both orders. A state with many labelled actions (the
one-step reward labels every feasible one) gives at most `PAIRS_PER_ACTION` pairs per
action, drawn without replacement among its pairs that are not ties.

At a step, every ordered pair of candidates is scored, `s(i, j) = (f(i, j) - f(j, i)) / 2`
(antisymmetric whatever the regressor learned), and the chosen action is the one with the
largest `sum_j s(i, j)`."""

from __future__ import annotations

import numpy as np

from harness import derive_seed, generator

PAIRS_PER_ACTION = 4


def pair_rows(features: np.ndarray, first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """The rows of the ordered pairs (first[p], second[p]) of one state's `features`."""
    a, b = features[first], features[second]
    return np.hstack([a - b, 0.5 * (a + b)])


def state_pairs(labels: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The unordered pairs (i < j) of one state's labelled actions that are not ties, at most
    `PAIRS_PER_ACTION` per action, drawn with `seed` when there are more."""
    labels = np.asarray(labels, float)
    first, second = np.triu_indices(len(labels), k=1)
    differ = labels[first] != labels[second]
    first, second = first[differ], second[differ]
    cap = PAIRS_PER_ACTION * len(labels)
    if len(first) > cap:
        kept = np.sort(generator(seed).choice(len(first), cap, replace=False))
        first, second = first[kept], second[kept]
    return first, second


def training_set(features: list, labels: list, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairs of every state (`features[s]`, `labels[s]`), each in both orders: rows,
    targets (+1 where the first action is worth more) and weights (the labels' difference)."""
    rows, signs, weights = [], [], []
    for index, (x, y) in enumerate(zip(features, labels)):
        y = np.asarray(y, float)
        first, second = state_pairs(y, derive_seed(seed, "pairs", index))
        if not len(first):
            continue
        gap = y[first] - y[second]
        rows += [pair_rows(x, first, second), pair_rows(x, second, first)]
        signs += [np.sign(gap), -np.sign(gap)]
        weights += [np.abs(gap)] * 2
    if not rows:
        raise ValueError("no state has two actions of different value: nothing to rank")
    return np.vstack(rows), np.concatenate(signs), np.concatenate(weights)


def borda(predict, features: np.ndarray) -> np.ndarray:
    """Each candidate's count of wins, `sum_j s(i, j)`, from `predict` (rows -> predictions)
    on every ordered pair of the candidates' `features`."""
    n = len(features)
    if n < 2:
        return np.zeros(n)
    first, second = np.nonzero(~np.eye(n, dtype=bool))
    scores = np.zeros((n, n))
    scores[first, second] = predict(pair_rows(features, first, second))
    return 0.5 * (scores - scores.T).sum(axis=1)
