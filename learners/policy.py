"""The learned policy: `argmax` over the feasible actions of a regressor's prediction on
the feature matrix `f = [f_IG, f_mot]` (all candidates in one `predict` call). It sees
only the belief-only observation. Pickled (a model file, a copy sent to a worker), its
scikit-learn forests are stored as `learners.forest.Forest` arrays, which predict the same
numbers."""

from __future__ import annotations

import numpy as np

from harness import feature_matrix, Observation, Policy

from .forest import portable


def predict(regressor, features: np.ndarray) -> np.ndarray:
    """`regressor.predict(features)`; a fitted single-output scikit-learn forest predicting
    in one thread predicts with its `Forest` (`learners.forest.portable`): the same numbers, without
    joblib's per-call dispatch (about 5 ms for 40 trees, paid at every step) or each tree's
    checks."""
    return portable(regressor).predict(features)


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
        """The state pickled: each convertible forest as a `Forest`."""
        state = dict(self.__dict__)
        state["regressors"] = [portable(r) for r in self.regressors]
        return state

    def regressor_for(self, t: int):
        return self.regressors[0] if self.stationary else self.regressors[min(t, len(self.regressors) - 1)]

    def act(self, obs: Observation, world=None) -> int:
        candidates, features = feature_matrix(obs, relative=self.relative_features, metrics=self.metrics,
                                              features=self.features, motion_penalty=self.motion_penalty)
        predicted = predict(self.regressor_for(obs.t), features)
        return int(candidates[int(np.argmax(predicted))])
