"""Common machinery of the imitation learners (estimator contract: parameters in
`__init__`, `fit(train, problem, oracle) -> self`, fitted state ending in `_`)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_serializer

from harness.belief import belief_factory
from harness.belief.features import feature_matrix
from harness.episode import Episode, run_episode
from harness.learner import Learner
from harness.problem import Problem
from harness.registry import load_entry_point
from harness.seeding import derive_seed, generator


DEFAULT_REGRESSOR = "sklearn.ensemble:RandomForestRegressor"
DEFAULT_REGRESSOR_PARAMS = {"n_estimators": 40, "min_samples_leaf": 5, "max_features": 0.33}


class LearnerParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    iterations: int = Field(5, ge=1, le=500, description="N: iterations of Alg. 2 (Agg learners)")
    rollins: int = Field(20, ge=1, le=100_000, description="m: roll-ins per iteration (per time step for FT)")
    alpha: float = Field(0.5, ge=0.0, le=1.0, description="mixture schedule beta_i = (1 - alpha)^(i - 1)")
    q_actions: int = Field(8, ge=1, le=100_000, description="k: actions labelled per state by reward-to-go")
    validation_fraction: float = Field(0.25, ge=0.0, lt=1.0)
    relative_features: bool = Field(False, description="also each metric relative to the state's best candidate")
    metrics: tuple[str, ...] = Field((), max_length=32, description="plug-in metric ids added as feature columns")
    regressor: str = Field(DEFAULT_REGRESSOR, description="'module:Class' of a scikit-learn regressor")
    regressor_params: dict = Field(default_factory=lambda: dict(DEFAULT_REGRESSOR_PARAMS))
    random_state: int | None = Field(None, ge=0)

    @field_validator("metrics")
    @classmethod
    def _known_metrics(cls, value: tuple) -> tuple:
        from harness.belief.metrics import metric

        for name in value:
            try:
                metric(name)
            except Exception as exc:  # UnknownId / PluginError: one line
                raise ValueError(str(exc)) from None
        if len(set(value)) != len(value):
            raise ValueError(f"a metric is listed twice: {list(value)}")
        return tuple(value)

    @model_serializer(mode="wrap")
    def _no_metrics_unsaid(self, handler):
        """No plug-in metric (the default) leaves no trace in dumps, so model hashes stay."""
        data = handler(self)
        if isinstance(data, dict) and not data.get("metrics"):
            data.pop("metrics", None)
        return data

    @field_validator("regressor")
    @classmethod
    def _regressor_class(cls, value: str) -> str:
        """The regressor and its parameters are checked here, before any world is rendered."""
        try:
            regressor = load_entry_point(value)
        except Exception as exc:  # PluginError: one line
            raise ValueError(str(exc)) from None
        if not (isinstance(regressor, type) and hasattr(regressor, "fit") and hasattr(regressor, "predict")):
            raise ValueError(f"{value!r} is not a class with fit and predict")
        return value

    @field_validator("regressor_params")
    @classmethod
    def _regressor_takes(cls, value: dict, info: ValidationInfo) -> dict:
        if "regressor" not in info.data:
            return value
        regressor = load_entry_point(info.data["regressor"])
        try:
            made = regressor(**value)
            if hasattr(made, "_validate_params"):  # scikit-learn checks types and ranges only when fitting
                made._validate_params()
        except (TypeError, ValueError) as exc:  # InvalidParameterError is a ValueError
            raise ValueError(f"{regressor.__name__} does not take these parameters: {str(exc)[:200]}") from None
        return value


@dataclass(frozen=True)
class Rollin:
    """One roll-in of a training iteration, drawn up front from its own seed, so the data
    do not depend on where or in which order roll-ins run."""

    index: int
    world: int          # index into the train split
    steps: int          # roll in this many steps, then label
    use_oracle: bool
    seed: int


def rollin_task(world, problem_spec, rollin: Rollin, policy, oracle, target: str, q_actions: int,
                belief_spec, relative_features: bool = False, metrics: tuple[str, ...] = ()):
    """Roll in and label one state (a distributable unit): (index, features, labels), or
    (index, None, None) when the episode ended before the step."""
    instance = world.load() if hasattr(world, "load") else world
    rng = generator(rollin.seed)
    problem = Problem(problem_spec, instance.distances)
    episode = Episode(instance, problem, True, belief_factory(belief_spec))
    if rollin.steps:
        policy.reset(rng, episode.graph, problem)
    for _ in range(rollin.steps):
        if episode.done:
            return rollin.index, None, None
        episode.step(episode.act(policy))
    if episode.done:
        return rollin.index, None, None
    observation = episode.observation()
    candidates = np.flatnonzero(observation.feasible)
    if target == "qval" and len(candidates) > q_actions:
        candidates = candidates[np.sort(rng.choice(len(candidates), q_actions, replace=False))]
    candidates, features = feature_matrix(observation, candidates, relative_features, metrics)
    return rollin.index, features, oracle.q_values(episode.ground_truth(), candidates)



class ImitationLearner(Learner):
    """Base class; subclasses set `target` ("reward" or "qval") and implement `_fit`."""

    Params = LearnerParams
    target = "reward"
    stationary = True

    # -- pieces ---------------------------------------------------------------------
    def default_oracle(self):
        if self.target == "reward":
            from oracles.greedy import GreedyOracle

            return GreedyOracle()
        from oracles.gcb import GCBOracle

        return GCBOracle()

    def make_regressor(self, seed: int):
        cls = load_entry_point(self.params.regressor, "regressor")
        kwargs = dict(self.params.regressor_params)
        try:
            return cls(**kwargs, random_state=seed % (2**32))
        except TypeError:
            return cls(**kwargs)

    def collect(self, train, problem_spec, rollins: list[Rollin], policies, oracle):
        """Run the roll-ins (on the executor when the split has one) and return the
        features and labels of those that reached their step, in roll-in order.
        `policies[i]` is roll-in i's policy (ignored where it uses the oracle)."""
        args = [(train.handle(r.world), problem_spec, r, oracle if r.use_oracle else policies[i], oracle,
                 self.target, self.params.q_actions, self._belief_spec, self.params.relative_features,
                 self.params.metrics)
                for i, r in enumerate(rollins)]
        results = sorted(train.run(rollin_task, args), key=lambda item: item[0])
        features = [x for _, x, _ in results if x is not None]
        labels = [y for _, _, y in results if y is not None]
        return features, labels

    def validate(self, policy, worlds, problem_spec) -> float:
        """Mean final reward of `policy` on the validation `worlds` (instances)."""
        scores = []
        for index, instance in enumerate(worlds):
            problem = Problem(problem_spec, instance.distances)
            result = run_episode(policy, instance, problem, derive_seed(self._seed, "validate", index),
                                 self._belief_factory)
            scores.append(result.final_reward)
        return float(np.mean(scores))

    # -- estimator contract -----------------------------------------------------------
    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):
        """Train on the `TrainSplit` `train` for the problem spec `problem`; returns self."""
        self._seed = self.params.random_state if self.params.random_state is not None else 0
        self._belief_spec = belief_spec
        self._belief_factory = belief_factory(belief_spec)
        self._progress = progress or (lambda message: None)
        oracle = oracle or self.default_oracle()
        started = time.perf_counter()
        self._fit(train, problem, oracle)
        self.fit_seconds_ = time.perf_counter() - started
        return self

    def _fit(self, train, problem, oracle):
        raise NotImplementedError

    def _fit_regressor(self, features: list, labels: list, seed: int):
        regressor = self.make_regressor(seed)
        regressor.fit(np.vstack(features), np.concatenate(labels))
        return regressor
