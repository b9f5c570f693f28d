"""A fitted single-output scikit-learn forest as plain arrays, for a trained policy's
pickles (its model file, and the copies sent to workers): `Forest.predict` gives the same
numbers as the forest's own prediction in one thread, bit for bit, and loading it needs
neither scikit-learn (whose `sklearn.ensemble` takes about a second to import, paid by
every process that reads a model) nor the scikit-learn version that fitted it.

The trees' nodes are concatenated: for node i, `feature[i]`, `threshold[i]`, its children
`children[i]` (left, right), `missing_left[i]` (where a NaN goes) and `value[i]`; a leaf
is its own child, and `roots` holds each tree's first node. The prediction (a compiled
kernel) follows each sample down each tree (`x[feature] <= threshold` goes left, with the
features in float32 as scikit-learn casts them), sums the trees' leaf values in tree order
and divides by their number, as `ForestRegressor.predict` does with `n_jobs=1`."""

from __future__ import annotations

import weakref

import numpy as np
from numba import njit

FORESTS = ("RandomForestRegressor", "ExtraTreesRegressor")


class Forest:
    """The arrays of a fitted forest (see the module's docstring)."""

    def __init__(self, feature, threshold, children, missing_left, value, roots, n_features: int):
        self.feature, self.threshold = np.asarray(feature, np.int32), np.asarray(threshold, np.float64)
        self.children = np.ascontiguousarray(children, np.int32).reshape(-1, 2)
        self.missing_left = np.asarray(missing_left, np.bool_)
        self.value, self.roots = np.asarray(value, np.float64), np.asarray(roots, np.intp)
        self.n_features_in_ = int(n_features)

    @classmethod
    def convertible(cls, regressor) -> bool:
        """Whether `regressor` is a fitted single-output scikit-learn forest that predicts
        in one thread (with more threads its trees' sum is taken in no fixed order)."""
        kind = type(regressor)
        return kind.__module__.startswith("sklearn.") and kind.__name__ in FORESTS \
            and getattr(regressor, "n_outputs_", 0) == 1 and getattr(regressor, "n_jobs", 0) in (None, 1) \
            and hasattr(regressor, "estimators_")

    @classmethod
    def from_sklearn(cls, regressor) -> "Forest":
        parts, start = [], 0
        for estimator in regressor.estimators_:
            tree = estimator.tree_
            n = tree.node_count
            leaf = tree.children_left[:n] < 0
            own = np.arange(start, start + n)
            left = np.where(leaf, own, tree.children_left[:n] + start)
            right = np.where(leaf, own, tree.children_right[:n] + start)
            missing = getattr(tree, "missing_go_to_left", np.zeros(n, np.uint8))[:n].astype(bool)
            parts.append((np.where(leaf, 0, tree.feature[:n]), tree.threshold[:n], np.stack([left, right], 1),
                          missing, tree.value[:n, 0, 0], start))
            start += n
        columns = list(zip(*parts))
        return cls(*(np.concatenate(c) for c in columns[:5]), roots=np.array(columns[5]),
                   n_features=regressor.n_features_in_)

    def predict(self, features) -> np.ndarray:
        x = np.ascontiguousarray(features, dtype=np.float32)
        if x.ndim != 2 or x.shape[1] != self.n_features_in_:
            raise ValueError(f"features of shape {x.shape}: this forest takes {self.n_features_in_} columns")
        if np.isinf(x).any():
            raise ValueError("features contain infinity")
        out = np.empty(len(x))
        _predict(x, self.feature, self.threshold, self.children, self.missing_left, self.value, self.roots, out)
        return out


_PORTABLE = weakref.WeakKeyDictionary()


def portable(regressor):
    """`regressor` as it is pickled: a fitted single-output forest as its `Forest`, made once
    per forest and process (ForwardTraining's roll-in policy at step t holds the t forests
    of the steps before, each sent again), anything else as it is."""
    if not Forest.convertible(regressor):
        return regressor
    forest = _PORTABLE.get(regressor)
    if forest is None:
        forest = _PORTABLE[regressor] = Forest.from_sklearn(regressor)
    return forest


@njit(cache=True, nogil=True)
def _predict(x, feature, threshold, children, missing_left, value, roots, out):
    for i in range(x.shape[0]):
        total = 0.0
        for root in roots:  # in tree order, as the forest adds its trees' predictions
            node = root
            while children[node, 0] != node:
                at = x[i, feature[node]]
                if np.isnan(at):
                    node = children[node, 0] if missing_left[node] else children[node, 1]
                else:
                    node = children[node, 0] if at <= threshold[node] else children[node, 1]
            total += value[node]
        out[i] = total / len(roots)


def warm() -> None:
    """Compile (or load) the prediction kernel, on a one-split forest."""
    Forest([0, 0, 0], [0.5, 0.0, 0.0], [[1, 2], [1, 1], [2, 2]], [True] * 3, [0.0, 1.0, 2.0], [0], 1).predict(
        np.zeros((1, 1)))
