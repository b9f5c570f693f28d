"""DAgger / AggreVaTe (the paper's Alg. 2): `reward_agg` imitates the clairvoyant one-step
reward, `qval_agg` the GCB reward-to-go, both with one stationary regressor."""

from __future__ import annotations

import time

import numpy as np

from harness.problem import Problem

from .base import ImitationLearner, split_train
from .policy import LearnedPolicy


class AggLearner(ImitationLearner):
    stationary = True

    def beta(self, iteration: int) -> float:
        """Probability of rolling in with the oracle in iteration `iteration` (1-based)."""
        return (1.0 - self.params.alpha) ** (iteration - 1)

    def _fit(self, train, problem_spec, oracle, rng):
        fit_worlds, val_worlds = split_train(train, self.params.validation_fraction)
        horizon = problem_spec.T
        features, labels = [], []
        learned = None
        self.history_, self.policies_ = [], []
        for iteration in range(1, self.params.iterations + 1):
            beta = self.beta(iteration)
            choices = []
            for _ in range(self.params.rollins):
                use_oracle = learned is None or bool(rng.random() < beta)
                choices.append(use_oracle)
                instance = fit_worlds[int(rng.integers(len(fit_worlds)))]
                t = int(rng.integers(horizon))  # t ~ U(1..T), here 0-based
                problem = Problem(problem_spec, instance.distances)
                episode = self.rollin(instance, problem, t, oracle if use_oracle else learned, rng)
                if episode is None:
                    continue
                x, y = self.label(episode, oracle, rng)
                features.append(x)
                labels.append(y)
            if not features:
                raise RuntimeError("no training state was reached (every roll-in ended before its step)")
            started = time.perf_counter()
            regressor = self._fit_regressor(features, labels, int(rng.integers(2**31)))
            fit_seconds = time.perf_counter() - started
            learned = LearnedPolicy([regressor], stationary=True)
            score = self.validate(learned, val_worlds, problem_spec)
            rows = int(sum(len(y) for y in labels))
            self.history_.append({"iteration": iteration, "beta": beta, "oracle_rollins": choices,
                                  "rows": rows, "validation": score, "fit_seconds": fit_seconds})
            self.policies_.append(learned)
            self._progress(f"iteration {iteration}/{self.params.iterations}: {rows} rows, "
                           f"validation {score:.3f}, beta {beta:.2f}")
        scores = [h["validation"] for h in self.history_]
        self.best_iteration_ = int(np.argmax(scores)) + 1  # ties: the earliest
        self.policy_ = self.policies_[self.best_iteration_ - 1]


class RewardAgg(AggLearner):
    """`reward_agg`: DAgger imitating the clairvoyant one-step reward."""

    target = "reward"


class QvalAgg(AggLearner):
    """`qval_agg`: AggreVaTe imitating the GCB reward-to-go."""

    target = "qval"
