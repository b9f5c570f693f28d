"""DAgger / AggreVaTe (the paper's Alg. 2): `reward_agg` imitates the clairvoyant one-step
reward, `qval_agg` the GCB reward-to-go, both with one stationary regressor."""

from __future__ import annotations

import time

from typing import Literal

import numpy as np
from pydantic import Field

from harness import derive_seed, generator, split_indices

from .base import ImitationLearner, Label, LearnerParams, Rollin
from .diagnostics import Diagnosis


class AggLearner(ImitationLearner):
    stationary = True

    def beta(self, iteration: int) -> float:
        """Probability of rolling in with the oracle in iteration `iteration` (1-based)."""
        return (1.0 - self.params.alpha) ** (iteration - 1)

    def draw_rollins(self, iteration: int, n_worlds: int, fit_worlds: list[int], horizon: int,
                     have_learner: bool) -> list[Rollin]:
        """The roll-ins of one iteration: world, step t ~ U(1..T) (used by `rollin_step:
        drawn`) and oracle-or-learner with probability beta_i (`mixture: rollin`; with
        `step` the roll-in carries beta_i and draws at each step), each from a seed derived
        from (iteration, roll-in)."""
        beta = self.beta(iteration) if have_learner else 1.0
        per_step = self.params.mixture == "step"
        out = []
        for j in range(self.params.rollins):
            seed = derive_seed(self._seed, "rollin", iteration, j)
            rng = generator(seed)
            use_oracle = (not have_learner) or bool(rng.random() < beta)
            if per_step:
                use_oracle = beta >= 1.0
            out.append(Rollin(j, fit_worlds[int(rng.integers(len(fit_worlds)))], int(rng.integers(horizon)),
                              use_oracle, seed, beta))
        return out

    def _fit(self, train, problem_spec, oracle):
        fit_worlds, val_worlds = split_indices(len(train), self.params.validation_fraction)
        features, labels = [], []
        learned = None
        self.history_, self.policies_ = [], []
        diagnosis = Diagnosis(self, train, val_worlds, problem_spec, oracle)
        for iteration in range(1, self.params.iterations + 1):
            rollins = self.draw_rollins(iteration, len(train), fit_worlds, problem_spec.T, learned is not None)
            x, y = self.collect(train, problem_spec, rollins, [learned] * len(rollins), oracle)
            features += x
            labels += y
            if not features:
                raise RuntimeError("no training state was reached (every roll-in ended before its step)")
            started = time.perf_counter()
            regressor = self._fit_regressor(features, labels, derive_seed(self._seed, "regressor", iteration))
            fit_seconds = time.perf_counter() - started
            learned = self.learned_policy([regressor], True)
            score, diagnostics = diagnosis.of(learned)
            rows = int(sum(len(v) for v in labels))
            beta = self.beta(iteration)
            self.history_.append({"iteration": iteration, "beta": beta,
                                  "oracle_rollins": [r.use_oracle for r in rollins],
                                  "rollin_steps": [step for _, step in self._reached], "rows": rows,
                                  "new_rows": int(sum(len(v) for v in y)), "states": len(labels),
                                  "validation": score, "fit_seconds": fit_seconds, **diagnostics})
            self.policies_.append(learned)
            self._progress(f"it {iteration}/{self.params.iterations}: {rows} rows, val {score:.3f}, "
                           f"beta {beta:.2f}")
        self.diagnostics_ = diagnosis.summary()
        scores = [h["validation"] for h in self.history_]
        self.best_iteration_ = int(np.argmax(scores)) + 1  # ties: the earliest
        self.policy_ = self.policies_[self.best_iteration_ - 1]


class RewardAggParams(LearnerParams):
    """reward_agg's defaults: labels minus the state's mean (`label: advantage`), chosen on
    40 validation worlds per dataset by the learner ladder (suites/paper/learner_ladder_r.yaml,
    docs/results/paper/learner_ladder/LADDER.md); the other options stay the paper's."""

    label: Label = Field(
        "advantage", description="regression target from a state's labels (see LearnerParams)")


class RewardAgg(AggLearner):
    """`reward_agg`: DAgger imitating the clairvoyant one-step reward."""

    Params = RewardAggParams
    target = "reward"


class QvalAggParams(LearnerParams):
    """qval_agg's defaults: m = 60 roll-ins per iteration and k = 16 actions labelled per
    state (chosen on validation worlds, suites/paper/qval_probe.yaml), and the training
    protocol the learner ladder chose on 40 validation worlds per dataset, three training
    seeds per rung (suites/paper/learner_ladder_q.yaml, docs/results/paper/learner_ladder/LADDER.md):
    learning to rank by the pairwise reduction (`label: pairwise`), the oracle's action among
    the stratified labelled ones, the labelled step among the states a roll-in reaches, the
    extended features."""

    rollins: int = Field(60, ge=1, le=100_000, description="m: roll-ins per iteration")
    q_actions: int = Field(16, ge=1, le=100_000, description="k: actions labelled per state by reward-to-go")
    label: Label = Field(
        "pairwise", description="regression target from a state's labels (see LearnerParams)")
    actions: Literal["uniform", "stratified", "all"] = Field("stratified", description="which k actions are labelled")
    rollin_step: Literal["drawn", "reached"] = Field("reached", description="the labelled step")
    features: Literal["paper", "extended"] = Field("extended", description="the named feature set")


class QvalAgg(AggLearner):
    """`qval_agg`: AggreVaTe imitating the GCB reward-to-go."""

    Params = QvalAggParams
    target = "qval"
