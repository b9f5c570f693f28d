"""The learned policy: `argmax` over the feasible actions of a regressor's prediction on
the feature matrix `f = [f_IG, f_mot]` (all candidates in one `predict` call). It sees
only the belief-only observation. Pickled (a model file, a copy sent to a worker), its
scikit-learn forests are stored as `learners.forest.Forest` arrays, which predict the same
numbers."""

from __future__ import annotations

import numpy as np

from harness.belief.features import feature_matrix
from harness.policy import Observation, Policy

from .forest import FORESTS, Forest


def predict(regressor, features: np.ndarray) -> np.ndarray:
    """`regressor.predict(features)`. For a single-output scikit-learn forest predicting in
    one thread, the same sum of its trees' predictions in the same order, then the same
    division (so the same numbers), without joblib's per-call dispatch (about 5 ms for 40
    trees, paid at every step) or each tree's fitted-state and tag checks (about 0.5 ms):
    a tree's prediction is its `tree_.predict`'s single column, as `DecisionTreeRegressor.predict`
    returns it. A `Forest` predicts with its arrays."""
    if isinstance(regressor, Forest):
        return regressor.predict(features)
    if type(regressor).__name__ in FORESTS and getattr(regressor, "n_outputs_", 0) == 1 \
            and regressor.n_jobs in (None, 1) and len(features):
        x = np.ascontiguousarray(features, dtype=np.float32)
        if np.isfinite(x).all() and x.shape[1] == regressor.n_features_in_:
            total = np.zeros(len(x))
            for tree in regressor.estimators_:
                total += tree.tree_.predict(x)[:, 0]
            total /= len(regressor.estimators_)
            return total
    return regressor.predict(features)


class LearnedPolicy(Policy):
    needs_belief = True

    # models stored before these options have none of them
    metrics: tuple[str, ...] = ()  # plug-in metric feature columns
    features = "paper"             # the named feature set
    motion_penalty = None          # lambda of the extended set's heuristic scores (None: the heuristics')

    def __init__(self, regressors: list, stationary: bool = True, relative_features: bool = False,
                 metrics: tuple[str, ...] = (), features: str = "paper", motion_penalty: float | None = None):
        self.params = None
        self.regressors = list(regressors)
        self.stationary = stationary
        self.relative_features = relative_features
        self.metrics = tuple(metrics)
        self.features = features
        self.motion_penalty = motion_penalty

    def __getstate__(self):
        """The state pickled: each convertible forest as a `Forest` (converted once per
        policy and list of regressors)."""
        state = dict(self.__dict__)
        ids, portable = state.pop("_portable", (None, None))
        if ids != [id(r) for r in self.regressors]:
            portable = [Forest.from_sklearn(r) if Forest.convertible(r) else r for r in self.regressors]
            self._portable = ([id(r) for r in self.regressors], portable)
        state["regressors"] = portable
        return state

    def regressor_for(self, t: int):
        return self.regressors[0] if self.stationary else self.regressors[min(t, len(self.regressors) - 1)]

    def act(self, obs: Observation, world=None) -> int:
        candidates, features = feature_matrix(obs, relative=self.relative_features, metrics=self.metrics,
                                              features=self.features, penalty=self.motion_penalty)
        predicted = predict(self.regressor_for(obs.t), features)
        return int(candidates[int(np.argmax(predicted))])
