"""The episode loop: start at `v_s`, let the policy pick a feasible node per step until
the horizon or no feasible action remains; record per-step normalised reward."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .errors import FairnessError
from .instance import HIT_NONE, Instance
from .policy import GraphView, Measurement, Observation, Policy, WorldView
from .problem import Problem, State
from .seeding import generator
from .voxels import popcount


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


def graph_view(instance: Instance) -> GraphView:
    """Pose graph geometry as fresh read-only copies (nothing points back to the instance)."""
    positions = np.array(instance.positions, copy=True)
    rotations = np.array(instance.rotations, copy=True)
    graph = GraphView(positions, rotations, instance.pose_graph().distances, int(instance.start))
    for array in (graph.positions, graph.rotations, graph.distances):
        array.setflags(write=False)
    return graph


def measurement(instance: Instance, node: int) -> Measurement:
    ranges = np.array(instance.ranges[node], dtype=np.float32, copy=True)
    hit = np.asarray(instance.hit_kind[node]) != HIT_NONE
    ranges.setflags(write=False)
    hit.setflags(write=False)
    return Measurement(int(node), ranges, hit)


def run_episode(policy: Policy, instance: Instance, problem: Problem, seed: int,
                belief_factory=None) -> EpisodeResult:
    """Run one episode; `belief_factory(instance_geometry)` makes the belief for policies
    that need one (it is updated here from each measurement, never from the world)."""
    started = time.perf_counter()
    graph = graph_view(instance)
    directions = np.array(instance.directions, copy=True)
    policy.reset(generator(seed), graph, problem)
    state = State(visited=[int(instance.start)])
    covered = instance.covered[instance.start].copy()
    visible = instance.visible_count
    norm = float(visible) if visible else 1.0
    measurements = [measurement(instance, instance.start)]
    belief = None
    if policy.needs_belief:
        if belief_factory is None:
            raise FairnessError("policy needs a belief but the runner gave no belief factory")
        belief = belief_factory(instance)
        belief.update(graph.positions[instance.start], graph.rotations[instance.start], directions,
                      measurements[0].ranges, measurements[0].hit)
    cumulative = [int(popcount(covered)) / norm]
    rewards: list[float] = []
    while not problem.done(state):
        feasible = problem.feasible(state)
        obs = Observation(t=state.t, horizon=problem.horizon, budget=problem.budget,
                          visited=tuple(state.visited), travel=state.travel, feasible=feasible,
                          graph=graph, directions=directions, max_range=instance.max_range,
                          measurements=tuple(measurements), belief=belief)
        if policy.clairvoyant:
            action = policy.act(obs, WorldView(instance.covered, covered, visible, state, problem))
        else:
            action = policy.act(obs)
        action = int(action)
        if not (0 <= action < len(feasible)) or not feasible[action]:
            raise PolicyError(f"policy chose node {action}, which is not feasible at step {state.t}")
        gain = int(popcount(instance.covered[action] & ~covered))
        covered |= instance.covered[action]
        state.travel += float(graph.distances[state.current, action])
        state.visited.append(action)
        state.t += 1
        rewards.append(gain / norm)
        cumulative.append(int(popcount(covered)) / norm)
        measurements.append(measurement(instance, action))
        if belief is not None:
            belief.update(graph.positions[action], graph.rotations[action], directions,
                          measurements[-1].ranges, measurements[-1].hit)
    steps = state.t
    while len(rewards) < problem.horizon:  # ended early: pad so curves align
        rewards.append(0.0)
        cumulative.append(cumulative[-1])
    return EpisodeResult(state.visited, rewards, cumulative, state.travel, steps,
                         time.perf_counter() - started)
