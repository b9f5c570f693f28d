"""`oracle_hallucinating`: the paper's hallucinating oracle as a runnable, non-clairvoyant
policy (docs/policies.md, "The hallucinating oracle"). It sees only what the robot measured:
it keeps the posterior over a bank of prior worlds (`oracles.bank`) and takes the action of
best posterior-expected value under the clairvoyant oracle's own measure, evaluated on each
bank world:

- Hidden-Unc: the expected one-step coverage gain, sum_i w_i |C_a^i minus covered^i| / F_i,
  each bank world's gain on its own covered-voxel bitsets of the nodes visited so far;
- Hidden-Con: the expected GCB reward-to-go Q = R + V_GCB, on the `top_worlds` bank worlds
  of largest weight (renormalised) and `top_actions` candidates: those the expected
  one-step gain ranks highest, or half of them and half by expected gain per metre
  (`shortlist`).

It is trained like a learner (its bank comes from the train split, never a test world) and
runs isolated like any other non-clairvoyant policy; the bank is rendered in its own process
at the episode's pose graph, cached there by (bank world, pose graph geometry)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from harness import GroundTruth, Learner, marginal_gains, Observation, Params, Policy, State

from . import bank as bank_module
from .gcb import q_values


class HallucinatingParams(Params):
    bank: Literal["train", "fresh"] = Field("train", description="the prior's worlds: drawn from the train split, "
                                                                  "or fresh seeds of its generator (never a test world)")
    bank_size: int = Field(50, ge=1, le=10_000, description="M: worlds in the bank")
    tolerance: float | None = Field(None, gt=0.0, le=100.0, description="metres: the range error's standard "
                                                                         "deviation (default: the voxel size)")
    floor: float = Field(0.05, gt=0.0, le=1.0, description="per-ray likelihood floor (1: a flat likelihood)")
    likelihood_rays: int = Field(2048, ge=1, le=1_000_000, description="rays per measurement the likelihood "
                                                                       "compares (evenly spaced)")
    top_worlds: int = Field(4, ge=1, le=10_000, description="Hidden-Con: bank worlds the reward-to-go is planned on")
    top_actions: int = Field(8, ge=1, le=100_000, description="Hidden-Con: candidates the reward-to-go is planned for")
    shortlist: Literal["gain", "gain_and_ratio"] = Field(
        "gain_and_ratio", description="Hidden-Con: which candidates: those of largest expected one-step gain, or "
                                      "half of them and half of largest expected gain per metre of travel (GCB's "
                                      "own criterion; the default, chosen on train worlds: docs/policies.md)")
    validation_worlds: int = Field(4, ge=0, le=10_000, description="the last train worlds, kept out of the bank "
                                                                      "and played for a validation score (0: none; "
                                                                      "the bank renders at each one's pose graph)")
    random_state: int | None = Field(None, ge=0)


@dataclass(frozen=True)
class Settings:
    tolerance: float
    floor: float
    likelihood_rays: int
    top_worlds: int
    top_actions: int
    shortlist: str = "gain"


class HallucinatingPolicy(Policy):
    """The fitted policy: the bank (by generator seed), the dataset that renders it, and the
    likelihood and planning settings. Holds no test world and sees only observations."""

    clairvoyant = False
    needs_belief = False

    def __init__(self, dataset, worlds, settings: Settings):
        self.params = None
        self.dataset = dataset
        self.worlds = tuple(worlds)
        self.settings = settings
        self.render_seconds = []

    def __getstate__(self):
        state = dict(self.__dict__)
        for name in ("rendered", "_ranges", "_log_weights", "_covered", "_seen", "_problem", "_rays", "rng"):
            state.pop(name, None)
        state["render_seconds"] = []
        return state

    def reset(self, rng, graph, problem) -> None:
        self.rng = rng
        self._problem = problem
        self.render_seconds = []
        self._rays = bank_module.ray_subset(bank_module.rendered_rays(self.dataset), self.settings.likelihood_rays)
        self.rendered = bank_module.render_bank(self.dataset, self.worlds, graph.positions, graph.rotations,
                                                graph.start, self._rays, on_render=self.render_seconds.append)
        self._ranges = np.stack([w.ranges for w in self.rendered])          # (M, n, R')
        self._log_weights = np.zeros(len(self.rendered))
        self._covered = [np.zeros(w.node_bits.shape[1], np.uint64) for w in self.rendered]
        self._seen = 0

    @property
    def weights(self) -> np.ndarray:
        """The posterior over the bank after the measurements seen so far."""
        return bank_module.normalised(self._log_weights)

    def observe(self, obs: Observation) -> None:
        """Fold the measurements not seen yet into the posterior and the bank worlds' coverage."""
        s = self.settings
        for m in obs.measurements[self._seen:]:
            observed = np.asarray(m.ranges)[self._rays]
            self._log_weights += bank_module.log_likelihood(observed, self._ranges[:, m.node], s.tolerance, s.floor,
                                                            obs.max_range)
            for covered, world in zip(self._covered, self.rendered):
                covered |= world.node_bits[m.node]
        self._seen = len(obs.measurements)

    def expected_gains(self) -> np.ndarray:
        """(n,) the posterior-expected one-step gain of every node (normalised per bank world)."""
        weights = self.weights
        out = np.zeros(len(self.rendered[0].node_bits))
        for weight, covered, world in zip(weights, self._covered, self.rendered):
            if weight > 0.0:
                out += weight * marginal_gains(world.node_bits, covered) / world.visible_count
        return out

    def expected_q(self, obs: Observation, actions: np.ndarray) -> np.ndarray:
        """Posterior-expected GCB reward-to-go of `actions` over the heaviest bank worlds."""
        weights = self.weights
        top = np.argsort(-weights, kind="stable")[: self.settings.top_worlds]
        top = top[weights[top] > 0.0]
        state = State(list(obs.visited), float(obs.travel), int(obs.t))
        out = np.zeros(len(actions))
        for i in top:
            world = self.rendered[i]
            truth = GroundTruth(world.node_bits, self._covered[i], world.visible_count, state, self._problem)
            out += weights[i] * q_values(truth, state.current, state.visited, state.travel,
                                         self._problem.horizon - state.t, actions)
        return out / weights[top].sum()

    def shortlist(self, obs: Observation, gains: np.ndarray, feasible: np.ndarray) -> np.ndarray:
        """Hidden-Con's candidates: the `top_actions` feasible nodes of largest expected gain,
        or (`gain_and_ratio`) the first half of them and, for the rest, those of largest
        expected gain per metre of travel not taken yet (ties: the lower node index)."""
        k = self.settings.top_actions
        by_gain = feasible[np.argsort(-gains[feasible], kind="stable")]
        if self.settings.shortlist == "gain":
            return by_gain[:k]
        distance = np.maximum(obs.graph.distances[obs.current, feasible], 1e-9)
        by_ratio = feasible[np.argsort(-gains[feasible] / distance, kind="stable")]
        chosen = list(by_gain[: -(-k // 2)])
        chosen += [int(a) for a in by_ratio if a not in chosen][: k - len(chosen)]
        return np.asarray(chosen, np.int64)

    def act(self, obs: Observation, world=None) -> int:
        self.observe(obs)
        gains = self.expected_gains()
        feasible = np.flatnonzero(obs.feasible)
        if obs.budget is None:
            return int(feasible[np.argmax(gains[feasible])])
        order = self.shortlist(obs, gains, feasible)
        values = self.expected_q(obs, order)
        if values.max() <= 0.0:  # nothing gains in any likely world: the nearest node keeps the budget
            return int(feasible[np.argmin(obs.graph.distances[obs.current, feasible])])
        best = values == values.max()
        return int(order[best].min())  # ties: the lowest node index


class HallucinatingOracle(Learner):
    """Trained like a learner: `fit` draws the bank from the train split (or fresh seeds)."""

    reuses_process = True  # its process keeps the rendered bank: its model's train worlds at each pose graph

    Params = HallucinatingParams
    kind = "reference"

    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None) -> "HallucinatingOracle":
        p = self.params
        started = time.perf_counter()
        seed = p.random_state if p.random_state is not None else 0
        n_val = min(p.validation_worlds, len(train) - 1)
        prior = range(len(train) - n_val)
        worlds = bank_module.bank_worlds(train, p.bank_size, p.bank, seed, prior)
        tolerance = p.tolerance if p.tolerance is not None else float(train.dataset.voxel_size)
        settings = Settings(tolerance, p.floor, p.likelihood_rays, p.top_worlds, p.top_actions, p.shortlist)
        self.policy_ = HallucinatingPolicy(train.dataset, worlds, settings)
        record = {"bank": p.bank, "bank_size": len(worlds), "bank_seeds": [w.seed for w in worlds],
                  "tolerance": tolerance, "floor": p.floor}
        if n_val:
            record["validation"] = self._validate(train, problem, range(len(train) - n_val, len(train)), seed)
            record["validation_worlds"] = [train[i].key for i in range(len(train) - n_val, len(train))]
        self.history_ = [record]
        self.best_iteration_ = 1 if n_val else None
        self.fit_seconds_ = time.perf_counter() - started
        if progress is not None:
            progress(f"bank of {len(worlds)} worlds ({p.bank})"
                     + (f", validation {record['validation']:.3f}" if n_val else ""))
        return self

    def _validate(self, train, problem_spec, indices, seed: int) -> float:
        """Mean final reward on the validation worlds (train split, outside the bank)."""
        from harness import derive_seed, play_episode

        scores = [play_episode(self.policy_, train[i], problem_spec, derive_seed(seed, "validate", i)).final_reward
                  for i in indices]
        return float(np.mean(scores))
