"""ForwardTraining (the paper's Alg. 1): one regressor per time step, each trained on the
states that the previous steps' learned policies reach (so its roll-in step is step t by
definition: `rollin_step` and `mixture` do not apply). `reward_ft` imitates the one-step
reward, `qval_ft` the GCB reward-to-go."""

from __future__ import annotations

import time

from harness import derive_seed, generator, split_indices

from .base import ImitationLearner, Rollin
from .diagnostics import Diagnosis


class ForwardTraining(ImitationLearner):
    stationary = False

    def _fit(self, train, problem_spec, oracle):
        fit_worlds, val_worlds = split_indices(len(train), self.params.validation_fraction)
        self.regressors_, self.history_ = [], []
        for t in range(problem_spec.T):
            rollin_policy = self.learned_policy(self.regressors_, False) if t else None
            rollins = []
            for j in range(self.params.rollins):
                seed = derive_seed(self._seed, "rollin", t, j)
                world = fit_worlds[int(generator(seed).integers(len(fit_worlds)))]
                rollins.append(Rollin(j, world, t, False, seed))
            features, labels = self.collect(train, problem_spec, rollins, [rollin_policy] * len(rollins), oracle)
            started = time.perf_counter()
            if features:
                regressor = self._fit_regressor(features, labels, derive_seed(self._seed, "regressor", t))
            elif self.regressors_:  # no roll-in reached step t: keep the previous step's regressor
                regressor = self.regressors_[-1]
            else:
                raise RuntimeError("no training state was reached at step 1")
            rows = int(sum(len(y) for y in labels))
            self.regressors_.append(regressor)
            self.history_.append({"step": t + 1, "rows": rows, "fit_seconds": time.perf_counter() - started})
            self._progress(f"step {t + 1}/{problem_spec.T}: {rows} rows")
        self.policy_ = self.learned_policy(self.regressors_, False)
        diagnosis = Diagnosis(self, train, val_worlds, problem_spec, oracle)
        score, diagnostics = diagnosis.of(self.policy_)
        self.diagnostics_ = diagnosis.summary()
        self.history_.append({"validation": score, **diagnostics})
        self.best_iteration_ = problem_spec.T
        self._progress(f"validation {score:.3f}")


class RewardFT(ForwardTraining):
    """`reward_ft`: ForwardTraining imitating the clairvoyant one-step reward."""

    target = "reward"


class QvalFT(ForwardTraining):
    """`qval_ft`: ForwardTraining imitating the GCB reward-to-go."""

    target = "qval"
