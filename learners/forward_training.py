"""ForwardTraining (the paper's Alg. 1): one regressor per time step, each trained on the
states that the previous steps' learned policies reach. `reward_ft` imitates the one-step
reward, `qval_ft` the GCB reward-to-go."""

from __future__ import annotations

import time

from harness.problem import Problem

from .base import ImitationLearner, split_train
from .policy import LearnedPolicy


class ForwardTraining(ImitationLearner):
    stationary = False

    def _fit(self, train, problem_spec, oracle, rng):
        fit_worlds, val_worlds = split_train(train, self.params.validation_fraction)
        self.regressors_, self.history_ = [], []
        for t in range(problem_spec.T):
            rollin_policy = LearnedPolicy(self.regressors_, stationary=False) if t else None
            features, labels = [], []
            for _ in range(self.params.rollins):
                instance = fit_worlds[int(rng.integers(len(fit_worlds)))]
                problem = Problem(problem_spec, instance.distances)
                episode = self.rollin(instance, problem, t, rollin_policy, rng)
                if episode is None:
                    continue
                x, y = self.label(episode, oracle, rng)
                features.append(x)
                labels.append(y)
            started = time.perf_counter()
            if features:
                regressor = self._fit_regressor(features, labels, int(rng.integers(2**31)))
            elif self.regressors_:  # no roll-in reached step t: keep the previous step's regressor
                regressor = self.regressors_[-1]
            else:
                raise RuntimeError("no training state was reached at step 1")
            rows = int(sum(len(y) for y in labels))
            self.regressors_.append(regressor)
            self.history_.append({"step": t + 1, "rows": rows, "fit_seconds": time.perf_counter() - started})
            self._progress(f"step {t + 1}/{problem_spec.T}: {rows} rows")
        self.policy_ = LearnedPolicy(self.regressors_, stationary=False)
        score = self.validate(self.policy_, val_worlds, problem_spec)
        self.history_.append({"validation": score})
        self.best_iteration_ = problem_spec.T
        self._progress(f"validation {score:.3f}")


class RewardFT(ForwardTraining):
    """`reward_ft`: ForwardTraining imitating the clairvoyant one-step reward."""

    target = "reward"


class QvalFT(ForwardTraining):
    """`qval_ft`: ForwardTraining imitating the GCB reward-to-go."""

    target = "qval"
