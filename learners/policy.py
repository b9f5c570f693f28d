"""The learned policy: `argmax` over the feasible actions of a regressor's prediction on
the feature matrix `f = [f_IG, f_mot]` (all candidates in one `predict` call). It sees
only the belief-only observation. Pickled (a model file, a copy sent to a worker), its
scikit-learn forests are stored as `learners.forest.Forest` arrays, which predict the same
numbers."""

from __future__ import annotations

import numpy as np

from harness import feature_matrix, FeatureSpec, Observation, PAPER_FEATURES, Policy

from .forest import portable


def predict(regressor, features: np.ndarray) -> np.ndarray:
    """`regressor.predict(features)`; a fitted single-output scikit-learn forest predicting
    in one thread predicts with its `Forest` (`learners.forest.portable`): the same numbers, without
    joblib's per-call dispatch (about 5 ms for 40 trees, paid at every step) or each tree's
    checks."""
    return portable(regressor).predict(features)


class LearnedPolicy(Policy):
    needs_belief = True

    def __init__(self, regressors: list, stationary: bool = True, feature_spec: FeatureSpec = PAPER_FEATURES,
                 pairwise: bool = False):
        self.params = None
        self.regressors = list(regressors)
        self.stationary = stationary
        self.feature_spec = feature_spec  # the columns it was trained on
        self.pairwise = pairwise  # its regressors compare two candidates (learners.pairwise)

    def __getstate__(self):
        """The state pickled: each convertible forest as a `Forest`."""
        state = dict(self.__dict__)
        state["regressors"] = [portable(r) for r in self.regressors]
        return state

    def __setstate__(self, state: dict):
        """A model stored before the feature options were one `FeatureSpec` kept them as
        attributes (some of them absent: the defaults); one stored before pairwise scoring
        existed scores pointwise."""
        state = dict(state)
        if "feature_spec" not in state:
            state["feature_spec"] = FeatureSpec(state.pop("features", "paper"), state.pop("relative_features", False),
                                                state.pop("metrics", ()), state.pop("motion_penalty", None))
        state.setdefault("pairwise", False)
        self.__dict__.update(state)

    def regressor_for(self, t: int):
        return self.regressors[0] if self.stationary else self.regressors[min(t, len(self.regressors) - 1)]

    def scores(self, features: np.ndarray, t: int) -> np.ndarray:
        """The candidates' scores at step `t` from their feature rows: the regressor's
        prediction, or with a pairwise regressor each one's wins over the others."""
        regressor = self.regressor_for(t)
        if self.pairwise:
            from .pairwise import borda

            return borda(lambda rows: predict(regressor, rows), features)
        return predict(regressor, features)

    def act(self, obs: Observation, world=None) -> int:
        candidates, features = feature_matrix(obs, spec=self.feature_spec)
        return int(candidates[int(np.argmax(self.scores(features, obs.t)))])
