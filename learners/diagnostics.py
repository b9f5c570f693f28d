"""Why a learner is weak, measured on validation worlds only (docs/policies.md, "Training
diagnostics"). A few validation states, reached by the oracle's roll-ins (at a step drawn
among the states reached), are labelled with every feasible action once per training;
each iteration's regressor is then scored on them:

- `state_share`: the share of the label variance that lies between states (the level a
  pooled regressor spends its capacity on; the argmax needs only the order within a state);
- `spearman`: the within-state Spearman correlation of prediction and label, averaged over
  the states whose labels are not all equal;
- `regret`: `Q(s, a*) - Q(s, a_chosen)`, a* the best labelled (every feasible) action;
- `travel_half` against `oracle_travel_half`: the travel spent by step T/2 on the
  validation episodes, the learner's and the oracle's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from harness import derive_seed

from .rollins import average_ranks, Rollin, rollin_task


def diagnostic_states(learner, train, val_worlds: list[int], problem_spec, oracle) -> list[tuple]:
    """(features, labels, step) of `learner.params.diagnostics` validation states, every feasible
    action labelled. The roll-ins are seeded by the validation worlds' keys alone (apart from
    training's, so training is unchanged), so every learner imitating the same oracle on a
    dataset is diagnosed on the same states."""
    n = learner.params.diagnostics
    if not n or not val_worlds:
        return []
    how = learner.params.labelling(learner.target, learner._belief_spec)
    how = replace(how, actions="all", rollin_step="reached", mixture="rollin")
    rollins = []
    for j in range(n):
        world = val_worlds[j % len(val_worlds)]
        rollins.append(Rollin(j, world, 0, True, derive_seed(0, "diagnostic", train[world].key, j)))
    args = [(train.handle(r.world), problem_spec, r, oracle, oracle, how) for r in rollins]
    results = sorted(train.run(rollin_task, args), key=lambda item: item[0])
    return [(x, y, info[1]) for _, x, y, info in results if x is not None and len(y)]


def state_share(states: list[tuple]) -> float:
    """Between-state share of the pooled label variance (NaN without variance)."""
    if not states:
        return float("nan")
    labels = np.concatenate([y for _, y, _ in states])
    total = labels.var()
    if total <= 0:
        return float("nan")
    between = sum(len(y) * (y.mean() - labels.mean()) ** 2 for _, y, _ in states) / len(labels)
    return float(between / total)


def ranking_scores(policy, states: list[tuple]) -> dict:
    """The within-state Spearman correlation and the regret of the learned policy's argmax
    (its regressor for each state's step)."""
    rhos, regrets = [], []
    for features, labels, t in states:
        predicted = policy.scores(features, t)
        regrets.append(float(labels.max() - labels[int(np.argmax(predicted))]))
        if np.ptp(labels) > 0 and np.ptp(predicted) > 0:
            rhos.append(spearman(predicted, labels))
        elif np.ptp(labels) > 0:
            rhos.append(0.0)  # a constant prediction ranks nothing
    return {"spearman": float(np.mean(rhos)) if rhos else float("nan"),
            "regret": float(np.mean(regrets)) if regrets else float("nan")}


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rank correlation: the Pearson correlation of the average ranks."""
    return float(np.corrcoef(average_ranks(a), average_ranks(b))[0, 1])


def travel_by_half(episodes: list, worlds: list, horizon: int) -> float:
    """Mean travel spent over the first T/2 steps of `episodes` (on `worlds`, in order)."""
    half = max(horizon // 2, 1)
    spent = []
    for result, instance in zip(episodes, worlds):
        nodes, distances = result.nodes[:half + 1], instance.distances
        spent.append(float(sum(distances[a, b] for a, b in zip(nodes, nodes[1:]))))
    return float(np.mean(spent)) if spent else float("nan")


class Diagnosis:
    """A training's validation: the validation score of each policy it is shown and, with
    `diagnostics` > 0, the diagnostics above (the oracle's own validation episodes and the
    labelled states computed once, when first needed)."""

    def __init__(self, learner, train, val_worlds: list[int], problem_spec, oracle):
        self.learner, self.problem_spec, self.train, self.indices = learner, problem_spec, train, list(val_worlds)
        self.worlds = [train[i] for i in val_worlds]
        self.enabled = bool(learner.params.diagnostics) and bool(val_worlds)
        self.states = diagnostic_states(learner, train, val_worlds, problem_spec, oracle) if self.enabled else []
        self.oracle_half = (travel_by_half(learner.validation_episodes(oracle, self.indices, problem_spec, True, train),
                                           self.worlds, problem_spec.T) if self.enabled else float("nan"))

    def of(self, policy) -> tuple[float, dict]:
        episodes = self.learner.validation_episodes(policy, self.indices, self.problem_spec, train=self.train)
        score = float(np.mean([r.final_reward for r in episodes]))
        if not self.enabled:
            return score, {}
        return score, {**ranking_scores(policy, self.states),
                       "travel_half": travel_by_half(episodes, self.worlds, self.problem_spec.T)}

    def summary(self) -> dict:
        if not self.enabled:
            return {}
        return {"states": len(self.states), "state_share": state_share(self.states),
                "oracle_travel_half": self.oracle_half}
