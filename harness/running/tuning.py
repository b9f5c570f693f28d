"""Tuning that never sees the test split. A policy parameter given as a list of values is
a candidate set (`rollins: [40, 80]`, `regressor_params: {n_estimators: [40, 100]}`,
`lambda: [0.0, 0.5]`): the suite's policy becomes the grid of candidates, each trained (a
learner) or run (any other policy) on the dataset's train split only and scored on its
validation part (the last quarter of the train worlds); the best validation score wins
(ties: the earliest candidate). Every candidate's score is kept in the model's history
and the report's manifest; only the chosen one is evaluated on the test split."""

from __future__ import annotations

import numpy as np

from .. import registry
from ..contracts.learner import Learner, TrainSplit, is_learner, split_indices
from ..seeding import derive_seed

VALIDATION_FRACTION = 0.25


class Tuner(Learner):
    """Picks the best of a policy's candidates on the train split (see the module text)."""

    def __init__(self, policy_id: str, candidates: list[dict], random_state: int | None = None,
                 containment=None):
        self.policy_id = policy_id
        self.candidates = list(candidates)
        self.random_state = random_state
        self.containment = containment  # how a policy whose module the harness does not import is run

    def fit(self, train: TrainSplit, problem, oracle=None, belief_spec=None, progress=None) -> "Tuner":
        say = progress or (lambda message: None)
        cls = registry.resolve("policy", self.policy_id)
        seed = self.random_state if self.random_state is not None else 0
        _, validation = split_indices(len(train), VALIDATION_FRACTION)
        self.history_, policies = [], []
        for index, candidate in enumerate(self.candidates):
            if is_learner(cls):
                learner = cls(**{**candidate, "random_state": seed})
                learner.fit(train, problem, oracle=oracle, belief_spec=belief_spec, progress=progress)
                policy = learner.policy_
                scores = [h["validation"] for h in learner.history_ if h.get("validation") is not None]
                if not scores:
                    raise ValueError(f"policy {self.policy_id!r}: candidate {self._tuned(candidate)} has no "
                                     "validation score to be tuned by")
                score = float(max(scores))
            elif getattr(cls, "remote", None) is not None:  # it runs only in its own process
                policy = Chosen(self.policy_id, candidate)
                score = self._score(policy, [train[i] for i in validation], problem, belief_spec, seed, index,
                                    self.containment)
            else:  # its validation episodes run on the executor's workers, each seeded by its index
                policy = cls(**candidate)
                score = float(np.mean(train.run(tune_task, [(train.handle(i), problem, policy,
                                                             derive_seed(seed, "tune", index, k), belief_spec)
                                                            for k, i in enumerate(validation)])))
            self.history_.append({"iteration": index + 1, "candidate": candidate, "validation": score,
                                  "validation_worlds": [train[i].key for i in validation]})
            policies.append(policy)
            say(f"candidate {index + 1}/{len(self.candidates)} {self._tuned(candidate)}: validation {score:.4f}")
        self.best_iteration_ = int(np.argmax([h["validation"] for h in self.history_])) + 1
        self.policy_ = policies[self.best_iteration_ - 1]
        return self

    def _tuned(self, candidate: dict) -> dict:
        """The parameters in which the candidates differ (what a progress line needs)."""
        return {k: v for k, v in candidate.items() if any(c.get(k) != v for c in self.candidates)}

    @staticmethod
    def _score(policy: "Chosen", worlds, problem_spec, belief_spec, seed: int, index: int, containment) -> float:
        """Mean final reward of the `Chosen` candidate on the validation worlds (train
        split), each episode played in its own process (`containment`)."""
        from ..spec.config import PolicySpec
        from .isolation import IsolatedPolicy, sensor_geometry

        scores = []
        for k, instance in enumerate(worlds):
            player = IsolatedPolicy(PolicySpec(id=policy.policy_id, params=policy.params), None,
                                    sensor_geometry(instance), belief_spec, containment)
            scores.append(tune_task(instance, problem_spec, player, derive_seed(seed, "tune", index, k), belief_spec))
        return float(np.mean(scores))


def tune_task(world, problem_spec, policy, seed: int, belief_spec) -> float:
    """A candidate's final reward on one validation world (an instance or a handle): a
    distributable unit."""
    from ..episode import play_episode

    try:
        return play_episode(policy, world, problem_spec, seed, belief_spec).final_reward
    finally:
        if hasattr(policy, "close"):  # an isolated candidate: its process played this episode only
            policy.close()


class Chosen:
    """The stored choice of a tuned policy that the harness does not import: its id and
    parameters, made into the policy where it runs (`policies.make_policy`)."""

    def __init__(self, policy_id: str, params: dict):
        self.policy_id = policy_id
        self.params = dict(params)
