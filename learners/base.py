"""Common machinery of the imitation learners (estimator contract: parameters in
`__init__`, `fit(train, problem, oracle) -> self`, fitted state ending in `_`)."""

from __future__ import annotations

import inspect
import os
import time
import uuid
from dataclasses import replace
from typing import Literal

import numpy as np
from pydantic import ConfigDict, Field, ValidationInfo, field_validator, model_serializer, model_validator

from harness import derive_seed, FeatureSpec, Learner, load_entry_point, Params as PluginParams, play_episode

from .rollins import Labelling, Rollin, rollin_task, targets  # noqa: F401 (Rollin: public name)


DEFAULT_REGRESSOR = "sklearn.ensemble:RandomForestRegressor"
DEFAULT_REGRESSOR_PARAMS = {"n_estimators": 40, "min_samples_leaf": 5, "max_features": 0.33}
# How a state's labels become what the regressor learns (`targets`; `pairwise`: the pairs of
# learners.pairwise)
Label = Literal["absolute", "advantage", "regret", "rank", "pairwise"]


class LearnerParams(PluginParams):
    model_config = ConfigDict(populate_by_name=True)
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
    # How the learner is trained (docs/policies.md, "How the learners are trained"); the
    # values in LEGACY are the paper's protocol as first built, and leave no trace in dumps.
    label: Label = Field(
        "absolute", description="regression target from a state's labels: the value, minus the state's mean, "
                                "minus its best, the within-state rank, or which of two actions is worth more "
                                "(pairwise: the actions ranked by their wins)")
    actions: Literal["uniform", "stratified", "all"] = Field(
        "uniform", description="which k actions a state's reward-to-go labels (the one-step reward labels all)")
    rollin_step: Literal["drawn", "reached"] = Field(
        "drawn", description="the labelled step: drawn before the roll-in, or among the states it reaches")
    mixture: Literal["rollin", "step"] = Field("rollin", description="oracle-or-learner drawn per roll-in or per step")
    features: Literal["paper", "extended"] = Field("paper", description="the named feature set")
    motion_penalty: float | None = Field(None, alias="lambda", ge=0.0, le=100.0,
                                         description="lambda of the extended features' heuristic scores "
                                                     "(default: the heuristics' own)")
    diagnostics: int = Field(8, ge=0, le=1000, description="validation states labelled with every feasible "
                                                           "action for the training diagnostics (0: none)")

    @field_validator("metrics")
    @classmethod
    def _known_metrics(cls, value: tuple) -> tuple:
        from harness import metric

        for name in value:
            try:
                metric(name)
            except Exception as exc:  # UnknownId / PluginError: one line
                raise ValueError(str(exc)) from None
        if len(set(value)) != len(value):
            raise ValueError(f"a metric is listed twice: {list(value)}")
        return tuple(value)

    @model_serializer(mode="wrap")
    def _legacy_unsaid(self, handler):
        """No plug-in metric, and a first-protocol value (`LEGACY`) that is also this
        learner's own default, leave no trace in dumps (the model keys of suites made before
        the options stay). A first-protocol value that differs from the learner's default
        (`label: absolute` for reward_agg) stays: the dump is what the learner is rebuilt from."""
        data = handler(self)
        if isinstance(data, dict):
            if not data.get("metrics"):
                data.pop("metrics", None)
            fields = type(self).model_fields
            for key, value in LEGACY.items():
                if key in data and data[key] == value and key in fields and fields[key].default == value:
                    data.pop(key)
        return data

    def labelling(self, target: str, belief_spec) -> Labelling:
        return Labelling(target, self.q_actions, self.actions, self.rollin_step, self.mixture, self.feature_spec(),
                         belief_spec)

    def feature_spec(self) -> FeatureSpec:
        """The columns this learner's feature matrix holds."""
        return FeatureSpec(self.features, self.relative_features, self.metrics, self.motion_penalty)

    @field_validator("regressor")
    @classmethod
    def _regressor_class(cls, value: str) -> str:
        """The regressor and its parameters are checked here, before any world is rendered
        (the default forest with its default parameters is known to be fine: checking it
        would import scikit-learn, about a second, in every process that reads a suite)."""
        if value == DEFAULT_REGRESSOR:
            return value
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
        if "regressor" not in info.data or (info.data["regressor"] == DEFAULT_REGRESSOR
                                             and value == DEFAULT_REGRESSOR_PARAMS):
            return value
        regressor = load_entry_point(info.data["regressor"])
        try:
            made = regressor(**value)
            if hasattr(made, "_validate_params"):  # scikit-learn checks types and ranges only when fitting
                made._validate_params()
        except (TypeError, ValueError) as exc:  # InvalidParameterError is a ValueError
            raise ValueError(f"{regressor.__name__} does not take these parameters: {str(exc)[:200]}") from None
        return value

    @model_validator(mode="after")
    def _pairs_weighted(self):
        """`label: pairwise` weighs each pair by its labels' difference: the regressor's fit
        must take `sample_weight`."""
        if self.label == "pairwise" and self.regressor != DEFAULT_REGRESSOR:  # the forest takes weights
            fit = load_entry_point(self.regressor).fit
            if "sample_weight" not in inspect.signature(fit).parameters:
                raise ValueError(f"label 'pairwise' weighs its pairs: {self.regressor}'s fit takes no sample_weight")
        return self


# the default number of diagnostic states changes no model (only its history): unsaid too
LEGACY = {"label": "absolute", "actions": "uniform", "rollin_step": "drawn", "mixture": "rollin",
          "features": "paper", "motion_penalty": None, "diagnostics": 8}


def validation_task(world, problem_spec, policy, seed: int, belief_spec, clairvoyant: bool):
    """One validation episode (a distributable unit): `policy` on the instance (or handle)
    `world`, with a fresh belief of `belief_spec`."""
    return play_episode(policy, world, problem_spec, seed, belief_spec, clairvoyant)


class ImitationLearner(Learner):
    """Base class; subclasses set `target` ("reward" or "qval") and implement `_fit`."""

    Params = LearnerParams
    target = "reward"
    stationary = True
    model_imports = ("joblib", "learners.policy",  # a model file's forests are arrays (learners.forest)
                     "scipy.spatial.transform")  # the motion features' rotations, imported lazily by the features

    @classmethod
    def rows_per_state(cls, params: dict, labelled: int) -> tuple[int, int]:
        """(training rows, their width in feature rows) of one state with `labelled` labelled
        actions, for the suite's memory estimate: one row each, or with `label: pairwise`
        each pair kept in both orders, a pair's row two feature rows wide (`learners.pairwise`)."""
        if params.get("label") != "pairwise":
            return labelled, 1
        from .pairwise import PAIRS_PER_ACTION

        return 2 * min(labelled * (labelled - 1) // 2, PAIRS_PER_ACTION * labelled), 2

    @classmethod
    def warm_models(cls) -> None:
        """Also the module of a regressor by default other than the forest (whose models are
        arrays): a trained policy's model file names it (`examples/knn.py`'s)."""
        super().warm_models()
        import importlib

        from .forest import warm

        warm()
        for module in cls.model_modules({}):
            importlib.import_module(module)

    @classmethod
    def model_modules(cls, params: dict) -> tuple[str, ...]:
        """The modules a trained policy's model unpickles with, from its suite `params`: the
        module of its regressor (the class's default where `params` names none) unless it
        is the forest, whose models are arrays (its fork server imports them, not every
        episode's process)."""
        regressor = params.get("regressor", cls.Params.model_fields["regressor"].default)
        return () if not isinstance(regressor, str) or regressor == DEFAULT_REGRESSOR else (regressor.partition(":")[0],)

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
        how = self.params.labelling(self.target, self._belief_spec)
        if not self.stationary:  # ForwardTraining labels step t of its loop, rolled in by the learner
            how = replace(how, rollin_step="drawn", mixture="rollin", prefix=self._prefix)
        shared = {}  # each distinct policy sent to the workers once (`TrainSplit.share`)
        for policy in policies:
            if id(policy) not in shared:
                shared[id(policy)] = None if policy is None else train.share(policy)
        args = [(train.handle(r.world), problem_spec, r, oracle if r.use_oracle else shared[id(policies[i])], oracle,
                 how) for i, r in enumerate(rollins)]
        results = sorted(train.run(rollin_task, args), key=lambda item: item[0])
        features = [x for _, x, _, _ in results if x is not None]
        labels = [y for _, _, y, _ in results if y is not None]
        self._reached = [info for *_, info in results]  # (states reached, labelled step) per roll-in
        return features, labels

    def learned_policy(self, regressors: list, stationary: bool):
        from .policy import LearnedPolicy

        p = self.params
        return LearnedPolicy(regressors, stationary, p.feature_spec(), pairwise=p.label == "pairwise")

    def validate(self, policy, worlds, problem_spec) -> float:
        """Mean final reward of `policy` on the validation `worlds` (instances)."""
        return float(np.mean([r.final_reward for r in self.validation_episodes(policy, worlds, problem_spec)]))

    def validation_episodes(self, policy, worlds, problem_spec, clairvoyant: bool = False, train=None) -> list:
        """`policy`'s episodes on the validation `worlds`: instances, or indices into the
        `TrainSplit` `train`, whose episodes then run on its executor. The i-th episode's
        seed is derived from i alone, so the episodes are the same wherever they run."""
        sent = train.share(policy) if train is not None else policy
        args = [(train.handle(w) if train is not None else w, problem_spec, sent,
                 derive_seed(self._seed, "validate", index), self._belief_spec, clairvoyant)
                for index, w in enumerate(worlds)]
        return train.run(validation_task, args) if train is not None else [validation_task(*a) for a in args]

    # -- estimator contract -----------------------------------------------------------
    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):
        """Train on the `TrainSplit` `train` for the problem spec `problem`; returns self."""
        self._seed = self.params.random_state if self.params.random_state is not None else 0
        self._threads = len(os.sched_getaffinity(0)) if getattr(train, "map", None) is not None else 1
        self._prefix = uuid.uuid4().hex  # names this training's roll-in states (rollins.resumed)
        self._belief_spec = belief_spec
        self._progress = progress or (lambda message: None)
        oracle = oracle or self.default_oracle()
        started = time.perf_counter()
        self._fit(train, problem, oracle)
        self.fit_seconds_ = time.perf_counter() - started
        return self

    def _fit(self, train, problem, oracle):
        raise NotImplementedError

    def _fit_regressor(self, features: list, labels: list, seed: int):
        """Fit on every state's rows, each state's labels turned into targets by `label`.
        When the roll-ins run on workers (which wait meanwhile), a scikit-learn forest whose
        `n_jobs` the suite left unset grows its trees in one thread per core of this process
        (the trees are seeded before they grow, so the same forest) and is handed back with
        `n_jobs` unset again."""
        regressor = self.make_regressor(seed)
        threads = getattr(self, "_threads", 1)  # set by fit
        threaded = threads > 1 and "n_jobs" not in self.params.regressor_params and \
            hasattr(regressor, "n_estimators") and getattr(regressor, "n_jobs", 0) is None
        if threaded:
            regressor.set_params(n_jobs=threads)
        if self.params.label == "pairwise":
            from .pairwise import training_set

            rows, signs, weights = training_set(features, labels, derive_seed(seed, "pairwise"))
            regressor.fit(rows, signs, sample_weight=weights)
        else:
            regressor.fit(np.vstack(features), np.concatenate([targets(y, self.params.label) for y in labels]))
        if threaded:
            regressor.set_params(n_jobs=None)
        return regressor
