"""The episode loop: start at `v_s`, let the policy pick a feasible node per step until
the horizon or no feasible action remains; record per-step normalised reward."""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np

from .errors import FairnessError
from .sensing.instance import HIT_NONE, Instance
from .contracts.policy import GraphView, Measurement, Observation, Policy, GroundTruth
from .contracts.problem import Problem, State
from .seeding import generator
from .sensing.voxels import popcount


class PolicyError(RuntimeError):
    """A policy returned an action that is not feasible."""


@dataclass
class EpisodeResult:
    nodes: list[int]          # visited nodes, start first
    rewards: list[float]      # per step t = 1..T (0 after the episode ended early)
    cumulative: list[float]   # t = 0..T; cumulative[0] is the start node's coverage
    travel: float
    steps: int                # steps actually taken
    wall_time: float

    @property
    def final_reward(self) -> float:
        return self.cumulative[-1]


def frozen(array, dtype=None) -> np.ndarray:
    """A copy of `array` that cannot be made writeable again: its memory is an immutable
    bytes object, so `setflags(write=True)` raises (a policy cannot change what it is shown,
    nor what the harness computes from)."""
    array = np.ascontiguousarray(array, dtype=dtype)
    return np.frombuffer(array.tobytes(), dtype=array.dtype).reshape(array.shape)


def graph_view(instance: Instance) -> GraphView:
    """Pose graph geometry as fresh frozen copies (nothing points back to the instance)."""
    return GraphView(frozen(instance.positions), frozen(instance.rotations), frozen(instance.distances),
                     int(instance.start))


def measurement(instance: Instance, node: int) -> Measurement:
    return Measurement(int(node), frozen(instance.ranges[node], np.float32),
                       frozen(np.asarray(instance.hit_kind[node]) != HIT_NONE))


class Episode:
    """One episode stepped from outside: the observation a policy sees, the world view only
    a clairvoyant policy may see, and `step(action)`. `run_episode` and the learners'
    roll-ins both drive this, so there is one episode semantics."""

    def __init__(self, instance: Instance, problem: Problem, with_belief: bool = False, belief_factory=None):
        self.instance = instance
        self.problem = problem
        self.graph = graph_view(instance)
        self.directions = np.array(instance.directions, copy=True)
        self.state = State(visited=[int(instance.start)])
        self.covered = instance.covered[instance.start].copy()
        self.visible = instance.visible_count
        self.norm = float(self.visible) if self.visible else 1.0
        self.measurements = [measurement(instance, instance.start)]
        self.belief = None
        if with_belief:
            if belief_factory is None:
                raise FairnessError("policy needs a belief but the runner gave no belief factory")
            self.belief = belief_factory(instance)
            self._integrate(self.measurements[0])
        self.cumulative = [int(popcount(self.covered)) / self.norm]
        self.rewards: list[float] = []

    def _integrate(self, m: Measurement) -> None:
        self.belief.update(self.graph.positions[m.node], self.graph.rotations[m.node], self.directions,
                           m.ranges, m.hit)

    @property
    def done(self) -> bool:
        """Whether the episode has ended (T steps taken, or no node feasible)."""
        return self.problem.done(self.state)

    def observation(self) -> Observation:
        """What a non-clairvoyant policy sees now (`Observation`)."""
        state = self.state
        return Observation(t=state.t, horizon=self.problem.horizon, budget=self.problem.budget,
                           visited=tuple(state.visited), travel=state.travel,
                           feasible=self.problem.feasible(state), graph=self.graph, directions=self.directions,
                           max_range=self.instance.max_range, measurements=tuple(self.measurements),
                           belief=self.belief, image_shape=tuple(self.instance.image_shape))

    def ground_truth(self) -> GroundTruth:
        """The true world: for clairvoyant policies and for training labels only."""
        return GroundTruth(self.instance.covered, self.covered, self.visible, self.state, self.problem)

    def step(self, action: int) -> float:
        """Move to node `action`, measure there and integrate the measurement.

        Args:
            action: a feasible node's index (anything else raises `PolicyError`).

        Returns:
            The step's reward: its normalised marginal coverage gain.
        """
        feasible = self.problem.feasible(self.state)
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
            raise PolicyError(f"policy {self.policy_name} returned {action!r:.80} ({type(action).__name__}) at step "
                              f"{self.state.t}, not a node index (int)")
        action = int(action)
        if not (0 <= action < len(feasible)) or not feasible[action]:
            raise PolicyError(f"policy {self.policy_name} chose node {action}, which is not feasible at step "
                              f"{self.state.t}")
        gain = int(popcount(self.instance.covered[action] & ~self.covered))
        self.covered |= self.instance.covered[action]
        self.state.travel += float(self.problem.distances[self.state.current, action])
        self.state.visited.append(action)
        self.state.t += 1
        self.rewards.append(gain / self.norm)
        self.cumulative.append(int(popcount(self.covered)) / self.norm)
        self.measurements.append(measurement(self.instance, action))
        if self.belief is not None:
            self._integrate(self.measurements[-1])
        return gain / self.norm

    def skip(self) -> float:
        """A step that does not move: nothing is measured, the reward is 0 and the step
        counts toward the horizon (the Gymnasium environment's answer to an infeasible
        action; the harness's own policies never take one)."""
        self.state.t += 1
        self.rewards.append(0.0)
        self.cumulative.append(self.cumulative[-1])
        return 0.0

    def snapshot(self) -> "Episode":
        """An independent copy of the episode as it stands, to be stepped on its own: the
        world, the problem, the pose graph, the measurements so far (immutable) and the belief's pose-graph
        rays are shared; the state, the coverage, the rewards and the belief are copied."""
        shared = [self.instance, self.problem, self.graph, self.directions, *self.measurements]
        if self.belief is not None:
            shared += [getattr(self.belief, "node_rays", None), getattr(self.belief, "grid", None)]
        return copy.deepcopy(self, {id(item): item for item in shared if item is not None})

    policy_name = "?"

    def act(self, policy: Policy, clairvoyant: bool | None = None) -> int:
        """Ask `policy` for an action: the world goes only to clairvoyant policies, as the
        caller (from the registered class) or else the policy's class says; an attribute
        a policy object sets on itself counts for nothing."""
        self.policy_name = getattr(policy, "display_name", None) or type(policy).__name__
        if clairvoyant is None:
            clairvoyant = getattr(type(policy), "clairvoyant", False) is True
        obs = self.observation()
        return policy.act(obs, self.ground_truth()) if clairvoyant else policy.act(obs)


def run_episode(policy: Policy, instance: Instance, problem: Problem, seed: int,
                belief_factory=None, clairvoyant: bool | None = None) -> EpisodeResult:
    """Run one episode; `belief_factory(instance)` makes the belief for policies that need
    one (it is updated here from each measurement, never from the world). `clairvoyant`:
    whether the registered policy class is (default: the policy's class)."""
    started = time.perf_counter()
    episode = Episode(instance, problem, policy.needs_belief, belief_factory)
    policy.reset(generator(seed), episode.graph, Problem(problem.spec, episode.graph.distances))
    while not episode.done:
        episode.step(episode.act(policy, clairvoyant))
    rewards, cumulative = list(episode.rewards), list(episode.cumulative)
    while len(rewards) < problem.horizon:  # ended early: pad so curves align
        rewards.append(0.0)
        cumulative.append(cumulative[-1])
    return EpisodeResult(episode.state.visited, rewards, cumulative, episode.state.travel, episode.state.t,
                         time.perf_counter() - started)


def play_episode(policy: Policy, world, problem_spec, seed: int, belief_spec=None,
                 clairvoyant: bool | None = None) -> EpisodeResult:
    """One episode of `policy` on `world` (an `Instance`, or a handle whose `load()` gives
    one: how a task is sent a world by reference) under `problem_spec`, with a fresh
    belief of `belief_spec` where the policy needs one: a learner's validation episode, a
    tuning candidate's, a bank oracle's."""
    from .belief import belief_factory

    instance = world.load() if hasattr(world, "load") else world
    factory = belief_factory(belief_spec) if policy.needs_belief else None
    return run_episode(policy, instance, Problem(problem_spec, instance.distances), seed, factory, clairvoyant)
