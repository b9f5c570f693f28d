"""Only clairvoyant policies see the true world: a non-clairvoyant policy's observation
has no reference path to the instance, the scene or the coverage bitsets."""

import gc

import numpy as np
import pytest

from harness.spec.config import DatasetSpec, ProblemSpec

from harness.spec.suite import resolve_dataset
from harness.episode import run_episode
from harness.sensing.instance import Instance, render_instance
from harness.contracts.policy import Policy, GroundTruth
from harness.contracts.problem import Problem


def reachable(root, limit=200_000):
    """Every object reachable from `root` through references."""
    seen, stack, out = set(), [root], []
    while stack and len(seen) < limit:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, type):
            continue
        seen.add(id(obj))
        out.append(obj)
        stack.extend(gc.get_referents(obj))
    return out


class Spy(Policy):
    def __init__(self):
        super().__init__()
        self.calls = []

    def act(self, obs, *extra):
        self.calls.append((obs, extra))
        return int(np.flatnonzero(obs.feasible)[0])


@pytest.fixture(scope="module")
def instance():
    ds = resolve_dataset(DatasetSpec(name="x", world="parallel_lines", dimension=2, test=1), None)
    return render_instance(ds, 0)


def test_observation_has_no_path_to_the_world(instance):
    spy = Spy()
    run_episode(spy, instance, Problem(ProblemSpec(T=4), instance.distances), 0)
    assert len(spy.calls) == 4
    forbidden_arrays = [instance.covered, instance.hit_kind, instance.ranges, instance.surface]
    for obs, extra in spy.calls:
        assert extra == ()  # no world argument
        for obj in reachable(obs):
            assert not isinstance(obj, (Instance, GroundTruth))
            if isinstance(obj, np.ndarray):
                assert not any(obj is a or np.shares_memory(obj, a) for a in forbidden_arrays)
                assert obj.dtype != np.uint64  # no coverage bitsets of any kind


def test_observation_carries_only_visited_measurements(instance):
    spy = Spy()
    run_episode(spy, instance, Problem(ProblemSpec(T=3), instance.distances), 0)
    obs = spy.calls[-1][0]
    assert [m.node for m in obs.measurements] == list(obs.visited)
    assert not any(a.flags.writeable for a in (obs.graph.positions, obs.graph.distances))


def test_clairvoyant_policy_gets_the_world(instance):
    class Clairvoyant(Spy):
        clairvoyant = True

    spy = Clairvoyant()
    run_episode(spy, instance, Problem(ProblemSpec(T=2), instance.distances), 0)
    assert all(isinstance(extra[0], GroundTruth) for _, extra in spy.calls)


def test_belief_observation_has_no_path_to_the_world(instance):
    from harness.belief import OccupancyBelief, belief_factory

    class BeliefSpy(Spy):
        needs_belief = True

    spy = BeliefSpy()
    run_episode(spy, instance, Problem(ProblemSpec(T=3), instance.distances), 0, belief_factory(None))
    forbidden = [instance.covered, instance.hit_kind, instance.ranges, instance.surface]
    for obs, extra in spy.calls:
        assert isinstance(obs.belief, OccupancyBelief) and extra == ()
        for obj in reachable(obs):
            assert not isinstance(obj, (Instance, GroundTruth))
            if isinstance(obj, np.ndarray):
                assert not any(np.shares_memory(obj, a) for a in forbidden)
                assert obj.dtype != np.uint64


def test_what_a_policy_is_shown_cannot_be_made_writeable(instance):
    """In-process, a policy that re-enables writing to its distances (to travel for free)
    or to its measurements cannot: the arrays live in immutable memory."""

    class FreeTravel(Spy):
        def reset(self, rng, graph, problem):
            super().reset(rng, graph, problem)
            for array in (graph.distances, graph.positions, problem.distances):
                with pytest.raises(ValueError):
                    array.setflags(write=True)

        def act(self, obs, *extra):
            for array in (obs.graph.distances, obs.measurements[-1].ranges, obs.measurements[-1].hit):
                with pytest.raises(ValueError):
                    array.setflags(write=True)
            return super().act(obs, *extra)

    spy = FreeTravel()
    problem = Problem(ProblemSpec(kind="hidden_con", T=6, budget=4.0), instance.distances)
    result = run_episode(spy, instance, problem, 0)
    path = result.nodes
    assert result.travel == pytest.approx(sum(instance.distances[a, b] for a, b in zip(path, path[1:])))
    assert result.travel <= 4.0 + 1e-9


def test_an_instance_attribute_does_not_make_a_policy_clairvoyant(instance):
    """Clairvoyance is the registered class's: a (learned) policy object that declares
    itself clairvoyant is not handed the world."""
    spy = Spy()
    spy.clairvoyant = True
    run_episode(spy, instance, Problem(ProblemSpec(T=2), instance.distances), 0)
    assert all(extra == () for _, extra in spy.calls)
    spy = Spy()
    run_episode(spy, instance, Problem(ProblemSpec(T=2), instance.distances), 0, clairvoyant=False)
    assert all(extra == () for _, extra in spy.calls)
