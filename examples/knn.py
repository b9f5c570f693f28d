"""An example learner plug-in: the paper's RewardAgg (DAgger on the one-step reward) with a
k-nearest-neighbours regressor instead of a random forest. A learner follows the
estimator contract of `harness.contracts.learner.Learner`; this one inherits the whole algorithm
and changes only its parameter defaults."""

from __future__ import annotations

from pydantic import Field

from harness import register
from learners.aggrevate import RewardAgg
from learners.base import LearnerParams


class KnnParams(LearnerParams):
    regressor: str = Field("sklearn.neighbors:KNeighborsRegressor", description="'module:Class' of a regressor")
    regressor_params: dict = Field(default_factory=lambda: {"n_neighbors": 7, "weights": "distance"})


class KnnAgg(RewardAgg):
    """`knn_agg`: DAgger imitating the one-step reward with a k-NN regressor."""

    Params = KnnParams


register("policy", "knn_agg", "knn:KnnAgg", "learned: DAgger with k-nearest neighbours (example)")
