"""`oracle_gcb`: clairvoyant reward-to-go by generalized cost-benefit (Zhang & Vorobeychik
2016) for budgeted coverage. From the current node with remaining budget `b` and steps
`k`, grow a route by repeatedly adding the node of best marginal gain per marginal route
cost (route cost: an open TSP path from the current node, by cheapest insertion then
2-opt) while cost <= b and length <= k; compare with the best single feasible node; the
value is the coverage the better of the two gains. Without a budget the cost is ignored
(plain greedy over k steps)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness import GroundTruth, marginal_gains, NoParams, Observation, Policy, popcount

_EPS = 1e-9


def path_cost(distances: np.ndarray, start: int, route: list[int]) -> float:
    nodes = [start, *route]
    return float(sum(distances[a, b] for a, b in zip(nodes, nodes[1:])))


def two_opt(distances: np.ndarray, start: int, route: list[int]) -> list[int]:
    """Improve an open path start -> route by segment reversals until none helps."""
    nodes = [start, *route]
    improved = True
    while improved and len(nodes) > 3:
        improved = False
        for i in range(1, len(nodes) - 1):
            for j in range(i + 1, len(nodes)):
                a, b = nodes[i - 1], nodes[i]
                c = nodes[j]
                d_next = nodes[j + 1] if j + 1 < len(nodes) else None
                before = distances[a, b] + (distances[c, d_next] if d_next is not None else 0.0)
                after = distances[a, c] + (distances[b, d_next] if d_next is not None else 0.0)
                if after < before - 1e-12:
                    nodes[i:j + 1] = nodes[i:j + 1][::-1]
                    improved = True
    return nodes[1:]


def insertion_costs(distances: np.ndarray, start: int, route: list[int], candidates: np.ndarray):
    """Cheapest insertion of each candidate into the open path: (extra cost (k,), position (k,))."""
    nodes = np.array([start, *route])
    # inserting between nodes[i] and nodes[i+1], or appending after the last node
    a, b = nodes[:-1], nodes[1:]
    if len(route):
        between = distances[np.ix_(candidates, a)] + distances[np.ix_(candidates, b)] - distances[a, b][None, :]
    else:
        between = np.zeros((len(candidates), 0))
    append = distances[candidates, nodes[-1]][:, None]
    options = np.hstack([between, append])
    position = np.argmin(options, axis=1)
    return options[np.arange(len(candidates)), position], position + 1


@dataclass
class Plan:
    value: int             # surface voxels the plan newly covers
    route: list[int]       # in visiting order from the current node
    cost: float


def gcb_plan(node_bits: np.ndarray, covered: np.ndarray, distances: np.ndarray, current: int,
             candidates: np.ndarray, budget: float | None, steps: int) -> Plan:
    """The GCB route from `current` over `candidates` within `budget` (None: no budget)
    and `steps` nodes, or the best single node if that gains more."""
    candidates = np.asarray(candidates, dtype=np.int64)
    if steps <= 0 or len(candidates) == 0:
        return Plan(0, [], 0.0)
    if budget is not None:
        candidates = candidates[distances[current, candidates] <= budget + _EPS]
        if len(candidates) == 0:
            return Plan(0, [], 0.0)
    gains0 = marginal_gains(node_bits[candidates], covered)
    single = int(np.argmax(gains0))
    best_single = Plan(int(gains0[single]), [int(candidates[single])],
                       float(distances[current, candidates[single]]))
    route: list[int] = []
    cost = 0.0
    route_covered = covered.copy()
    open_mask = np.ones(len(candidates), bool)
    while len(route) < steps and open_mask.any():
        pool = candidates[open_mask]
        gains = marginal_gains(node_bits[pool], route_covered).astype(float)
        if budget is None:
            ratio = gains
            extra = np.zeros(len(pool))
            position = np.full(len(pool), len(route) + 1)
        else:
            extra, position = insertion_costs(distances, current, route, pool)
            fits = cost + extra <= budget + _EPS
            ratio = np.where(fits, gains / np.maximum(extra, _EPS), -1.0)
            # nodes that no longer fit never will (the route only grows): close them
            open_mask[np.flatnonzero(open_mask)[~fits]] = False
        if not len(ratio) or ratio.max() <= 0:
            break
        pick = int(np.argmax(ratio))
        node = int(pool[pick])
        route.insert(int(position[pick]) - 1, node)
        if budget is not None:
            route = two_opt(distances, current, route)
            cost = path_cost(distances, current, route)
        route_covered |= node_bits[node]
        open_mask[np.flatnonzero(candidates == node)[0]] = False
    value = int(popcount(route_covered) - popcount(covered))
    if best_single.value > value:
        return best_single
    return Plan(value, route, cost if budget is not None else path_cost(distances, current, route))


def q_values(world: GroundTruth, current: int, visited, travel: float, steps_left: int,
             actions: np.ndarray) -> np.ndarray:
    """Q(s, a) = R(s, a) + V(s + a) for each action (normalised by F(V, phi)): one-step
    gain plus the GCB value replanned from `a` with the budget and steps that remain."""
    distances = world.problem.distances
    budget = world.problem.budget
    norm = max(world.visible_count, 1)
    unvisited = np.ones(len(distances), bool)
    unvisited[list(visited)] = False
    out = np.empty(len(actions))
    for i, action in enumerate(np.asarray(actions, dtype=np.int64)):
        reward = int(popcount(world.node_bits[action] & ~world.covered))
        after = world.covered | world.node_bits[action]
        remaining = None if budget is None else budget - travel - distances[current, action]
        pool = unvisited.copy()
        pool[action] = False
        plan = gcb_plan(world.node_bits, after, distances, int(action), np.flatnonzero(pool), remaining,
                        steps_left - 1)
        out[i] = (reward + plan.value) / norm
    return out


class GCBOracle(Policy):
    """Replanning GCB: each step, plan from the current node and take the plan's first node."""

    Params = NoParams
    clairvoyant = True
    normalises = ("hidden_con", "known_con")  # the budgeted kinds: it plans within the budget

    def act(self, obs: Observation, world: GroundTruth | None = None) -> int:
        state = world.state
        budget = None if world.problem.budget is None else world.problem.budget - state.travel
        plan = gcb_plan(world.node_bits, world.covered, world.problem.distances, state.current,
                        np.flatnonzero(obs.feasible), budget, world.problem.horizon - state.t)
        if not plan.route:  # nothing gains: any feasible node, the nearest
            candidates = np.flatnonzero(obs.feasible)
            return int(candidates[np.argmin(world.problem.distances[state.current, candidates])])
        return int(plan.route[0])

    @staticmethod
    def q_values(world: GroundTruth, actions: np.ndarray) -> np.ndarray:
        """Reward plus GCB reward-to-go after each action (normalised)."""
        state = world.state
        return q_values(world, state.current, state.visited, state.travel, world.problem.horizon - state.t, actions)
