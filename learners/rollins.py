"""Roll-ins and labels of the imitation learners (docs/policies.md, "How the learners are
trained"): roll in on a train world to a state, choose the actions to label there, label
them with the oracle's value, and turn each state's labels into regression targets.

A roll-in's step is either drawn before it runs (`rollin_step: drawn`, the paper's
`t ~ U(1..T)`: a roll-in whose episode ends earlier gives no state) or drawn uniformly
among the states the roll-in actually reaches (`reached`, by reservoir sampling over its
states, so every roll-in gives one). Who rolls in is drawn once per roll-in (`mixture:
rollin`, the paper's) or at every step (`step`), with the oracle's probability beta."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from harness import (belief_factory, default_penalty, derive_seed, Episode, feature_matrix, FeatureSpec, generator,
                     heuristic_scores, PAPER_FEATURES)
from harness import Problem

LABELS = ("absolute", "advantage", "regret", "rank")  # and "pairwise" (learners.pairwise: not a target per action)
ACTIONS = ("uniform", "stratified", "all")


@dataclass(frozen=True)
class Rollin:
    """One roll-in of a training iteration, drawn up front from its own seed, so the data
    do not depend on where or in which order roll-ins run."""

    index: int
    world: int          # index into the train split
    steps: int          # `drawn`: roll in this many steps, then label (`reached`: unused)
    use_oracle: bool    # `mixture: rollin`: the oracle rolls in (else the learner)
    seed: int
    beta: float = 1.0   # `mixture: step`: the oracle's probability at each step


@dataclass(frozen=True)
class Labelling:
    """What a roll-in labels and how: the learner's settings a roll-in task needs."""

    target: str = "reward"              # "reward" (one-step) or "qval" (reward-to-go)
    q_actions: int = 8                  # k
    actions: str = "uniform"            # which actions are labelled (`ACTIONS`)
    rollin_step: str = "drawn"          # "drawn" or "reached"
    mixture: str = "rollin"             # "rollin" or "step"
    columns: FeatureSpec = PAPER_FEATURES  # the feature matrix's columns
    belief_spec: object = None
    prefix: str | None = None           # see `rollin_task`: the training whose learner roll-ins resume


# A process's latest learner roll-in state per (training, world): ForwardTraining's roll-in to
# step t follows the policies of steps 0..t-1, fixed once trained, so on one world it is the
# roll-in to any earlier step continued. The most recently used states are kept, up to
# PREFIX_BYTES of belief arrays per process (a 2D fig3 state holds about 4.5 MB, a 3D desk's 19 MB).
PREFIX_BYTES = 512 * 2**20
_PREFIXES: OrderedDict = OrderedDict()  # key -> (episode, bytes)


def best_heuristic_scores(obs, feasible: np.ndarray, motion_penalty: float | None) -> np.ndarray:
    """Each feasible action's best score over the six information-gain heuristics,
    `max_m m/sum(m) - lambda d/sum(d)` (`harness.heuristic_scores`)."""
    motion_penalty = default_penalty(obs.budget) if motion_penalty is None else motion_penalty
    return heuristic_scores(obs.belief.ig_nodes(feasible), obs.graph.distances[obs.current, feasible],
                            motion_penalty).max(axis=1)


def labelled_actions(episode: Episode, oracle, rng, how: Labelling) -> np.ndarray:
    """The actions labelled at the episode's state, sorted. The one-step reward is cheap:
    every feasible action. The reward-to-go labels k of them: `uniform` draws, or
    `stratified`: the oracle's own action, then a third of the rest the best by the
    heuristics' scores, a third the nearest, the others drawn uniformly; or `all`."""
    observation = episode.observation()
    feasible = np.flatnonzero(observation.feasible)
    k = how.q_actions
    if how.target != "qval" or how.actions == "all" or len(feasible) <= k:
        return feasible
    if how.actions == "uniform":
        return feasible[np.sort(rng.choice(len(feasible), k, replace=False))]
    chosen = [int(episode.act(oracle, clairvoyant=True))]
    rest = k - 1
    ranked = (feasible[np.argsort(-best_heuristic_scores(observation, feasible, how.columns.motion_penalty), kind="stable")],
              feasible[np.argsort(observation.graph.distances[observation.current, feasible], kind="stable")])
    for order in ranked:
        quota, taken = min(-(-rest // 3), k - len(chosen)), 0
        for node in order:
            if taken == quota:
                break
            if int(node) not in chosen:
                chosen.append(int(node))
                taken += 1
    left = np.setdiff1d(feasible, chosen)
    chosen += [int(a) for a in rng.choice(left, min(k - len(chosen), len(left)), replace=False)]
    return np.sort(np.asarray(chosen, np.int64))


def roll_in(episode: Episode, rollin: Rollin, policy, oracle, problem: Problem, rng, how: Labelling):
    """Roll `episode` in and return the state to label (an episode), or None when a
    `drawn` step lies past the episode's end; and the number of states the roll-in reached."""
    per_step = how.mixture == "step" and policy is not None and rollin.beta < 1.0
    coin = generator(derive_seed(rollin.seed, "mixture")) if per_step else None
    if per_step:
        policy.reset(rng, episode.graph, problem)
        oracle.reset(rng, episode.graph, problem)
        mover = lambda: oracle if coin.random() < rollin.beta else policy  # noqa: E731
    else:
        mover = lambda: policy  # noqa: E731
    if how.rollin_step == "drawn":
        if rollin.steps and not per_step:
            policy.reset(rng, episode.graph, problem)
        for _ in range(rollin.steps - episode.state.t):  # an episode resumed at its step t
            if episode.done:
                return None, episode.state.t
            episode.step(episode.act(mover()))
        return (None if episode.done else episode), episode.state.t + (0 if episode.done else 1)
    if not per_step:
        policy.reset(rng, episode.graph, problem)
    pick = generator(derive_seed(rollin.seed, "state"))
    kept, seen = None, 0
    while not episode.done:
        seen += 1
        if pick.random() * seen < 1.0:  # reservoir: each reached state kept with probability 1/seen
            kept = episode.snapshot()
        episode.step(episode.act(mover()))
    return kept, seen


def rollin_task(world, problem_spec, rollin: Rollin, policy, oracle, how: Labelling):
    """Roll in and label one state (a distributable unit): (index, features, labels,
    (states reached, labelled step)) with the oracle's raw values as labels, or
    (index, None, None, (reached, None)) when the roll-in gave no state."""
    instance = world.load() if hasattr(world, "load") else world
    rng = generator(rollin.seed)
    problem = Problem(problem_spec, instance.distances)
    key = (how.prefix, instance.key) if how.prefix and how.rollin_step == "drawn" and PREFIX_BYTES else None
    episode = resumed(key, rollin.steps) or Episode(instance, problem, True, belief_factory(how.belief_spec))
    state, reached = roll_in(episode, rollin, policy, oracle, problem, rng, how)
    if key is not None:
        keep(key, episode.snapshot())
    if state is None:
        return rollin.index, None, None, (reached, None)
    candidates = labelled_actions(state, oracle, rng, how)
    candidates, features = feature_matrix(state.observation(), candidates, how.columns)
    return rollin.index, features, oracle.q_values(state.ground_truth(), candidates), (reached, state.state.t)


def resumed(key, steps: int):
    """A copy of this process's latest roll-in state under `key` (a training's learner on one
    world), if it lies at or before step `steps`; else None. `Labelling.prefix` names the
    training: only a learner whose roll-in policy at each step stays fixed once trained
    (ForwardTraining's) sets it, so the state continued from here is the state a roll-in
    from step 0 reaches."""
    cached = _PREFIXES.get(key) if key is not None else None
    if cached is None or cached[0].state.t > steps:
        return None
    _PREFIXES.move_to_end(key)
    return cached[0].snapshot()


def keep(key, episode: Episode) -> None:
    """Store `episode` as `key`'s latest roll-in state; the least recently used go first
    beyond PREFIX_BYTES."""
    holders = (episode.belief, getattr(episode.belief, "palette", None))
    arrays = [episode.covered] + [v for holder in holders if hasattr(holder, "__dict__")
                                  for v in vars(holder).values() if isinstance(v, np.ndarray)]
    _PREFIXES.pop(key, None)
    _PREFIXES[key] = (episode, sum(a.nbytes for a in arrays))
    while sum(size for _, size in _PREFIXES.values()) > PREFIX_BYTES and len(_PREFIXES) > 1:
        _PREFIXES.popitem(last=False)


def targets(labels: np.ndarray, label: str) -> np.ndarray:
    """A state's regression targets from its labelled actions' values: `absolute` (the
    values), `advantage` (minus the state's mean), `regret` (minus the state's best: the
    paper's cost-sensitive cost, negated), `rank` (the within-state rank scaled to [0, 1],
    ties averaged; 0.5 for a single action)."""
    labels = np.asarray(labels, float)
    if label == "absolute":
        return labels
    if label == "advantage":
        return labels - labels.mean()
    if label == "regret":
        return labels - labels.max()
    if label == "rank":
        if len(labels) < 2:
            return np.full(len(labels), 0.5)
        return (average_ranks(labels) - 1.0) / (len(labels) - 1.0)
    raise ValueError(f"unknown label {label!r} (known: {', '.join(LABELS)})")


def average_ranks(values: np.ndarray) -> np.ndarray:
    """The ranks 1..n of `values`, ties given their mean rank (scipy.stats.rankdata's
    `average`, the same numbers; scipy.stats takes most of a second to import)."""
    values = np.asarray(values, float)
    order = np.argsort(values, kind="mergesort")
    ordered = values[order]
    group = np.cumsum(np.r_[True, ordered[1:] != ordered[:-1]]) - 1
    ends = np.cumsum(np.bincount(group)).astype(float)  # the last rank of each group of ties
    starts = np.r_[0.0, ends[:-1]] + 1.0
    ranks = np.empty(len(values))
    ranks[order] = (0.5 * (starts + ends))[group]
    return ranks
