"""The learned policy: `argmax` over the feasible actions of a regressor's prediction on
the feature matrix `f = [f_IG, f_mot]` (all candidates in one `predict` call). It sees
only the belief-only observation."""

from __future__ import annotations

import numpy as np

from harness.belief.features import feature_matrix
from harness.policy import Observation, Policy


class LearnedPolicy(Policy):
    needs_belief = True

    def __init__(self, regressors: list, stationary: bool = True, relative_features: bool = False):
        self.params = None
        self.regressors = list(regressors)
        self.stationary = stationary
        self.relative_features = relative_features

    def regressor_for(self, t: int):
        return self.regressors[0] if self.stationary else self.regressors[min(t, len(self.regressors) - 1)]

    def act(self, obs: Observation, world=None) -> int:
        candidates, features = feature_matrix(obs, relative=self.relative_features)
        predicted = self.regressor_for(obs.t).predict(features)
        return int(candidates[int(np.argmax(predicted))])
