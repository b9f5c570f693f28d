"""Policy isolation (`isolation: process` or `sandbox`): every non-clairvoyant policy runs
in a process of its own (one per policy and worker, started on first use, replaced when it
dies) that receives only what the observation holds: the pose graph geometry, the sensor
geometry, the problem, the state and each measurement once it is made. It builds its own
belief from those measurements (the same code, so the same numbers) and answers each step
with a node index in a format that cannot execute code here (`harness.sandbox`). Nothing
of the harness's memory (instance, world, store) exists in that process; with the sandbox
(bubblewrap) it cannot see the results folder, the instance cache, the suite file, the
harness's /proc or the network either. Every step has a time limit, and so has the episode."""

from __future__ import annotations

import atexit
import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..config import stable_hash
from ..policy import Observation, Policy
from ..sandbox import Child, ChildError

STARTUP_SECONDS = 300.0  # starting a policy process and importing its plug-ins (a cold numba cache compiles)
MAX_PROCESSES = 32       # policy processes one worker keeps; the least recently used is closed past that


@dataclass(frozen=True)
class SensorGeometry:
    """What a belief needs besides measurements: known to the robot before it moves."""

    grid: object
    directions: np.ndarray
    image_shape: tuple
    max_range: float
    positions: np.ndarray
    rotations: np.ndarray


def sensor_geometry(instance) -> SensorGeometry:
    """The part of an instance a policy process is sent (copies; no world content)."""
    return SensorGeometry(instance.grid, np.array(instance.directions), tuple(instance.image_shape),
                          float(instance.max_range), np.array(instance.positions), np.array(instance.rotations))


@dataclass(frozen=True)
class Containment:
    """How policy processes are started: `sandbox` under bubblewrap, else a plain process;
    the suite's plug-in modules and the folders they are found in; the time limits."""

    sandbox: bool
    plugins: tuple = ()
    folders: tuple = ()
    step_seconds: float | None = None
    episode_seconds: float | None = None


def containment(resolved):
    """How the suite's isolated policies run (None: in-process): sandboxed where bubblewrap
    can run (`harness.suite.plugin_set` says once when it cannot, and refuses `isolation:
    sandbox` there)."""
    from .. import registry
    from ..sandbox import bwrap_status

    suite = resolved.suite
    if suite.isolation == "none":
        return None
    return Containment(sandbox=bwrap_status()[0], plugins=tuple(suite.plugins), folders=tuple(registry.plugin_dirs()),
                       step_seconds=suite.limits.step_seconds, episode_seconds=suite.limits.episode_seconds)


class PolicyFailure(RuntimeError):
    """An isolated policy raised, ended its process, hung past a time limit or broke the protocol."""


_PROCESSES: "OrderedDict[str, Child]" = OrderedDict()


def close_policy_processes() -> None:
    """Close this process's policy processes (at the end of a run's episodes; a worker's
    end their own way: a sandboxed one dies with its parent, a plain one sees its pipe close)."""
    while _PROCESSES:
        _PROCESSES.popitem()[1].close()


atexit.register(close_policy_processes)


def policy_process(spec, model_path, containment: Containment) -> Child:
    """This worker's process for the policy `spec` (with its model), started if needed."""
    key = stable_hash({"spec": spec.model_dump(mode="json"), "model": model_path, "how": repr(containment)})
    child = _PROCESSES.get(key)
    if child is not None and child.alive():
        _PROCESSES.move_to_end(key)
        return child
    child = Child(containment.plugins, containment.folders, [model_path] if model_path else [], containment.sandbox)
    try:
        child.call("harness.running.policy_process:PolicyServer", STARTUP_SECONDS, "start")
        child.call(("plugins", list(containment.plugins)), STARTUP_SECONDS, "import its plug-ins")
    except ChildError as exc:
        child.kill()
        raise PolicyFailure(f"policy {spec.label!r} (isolated): {exc}") from None
    _PROCESSES[key] = child
    while len(_PROCESSES) > MAX_PROCESSES:
        _PROCESSES.popitem(last=False)[1].close()
    return child


_WARMED: set = set()


def warm_belief_kernels(geometry: SensorGeometry, belief_spec) -> None:
    """Compile (or load) here, once per process and kind of grid, the belief's kernels a
    policy process will call: a sandboxed process cannot write the compiled-kernel cache
    (it sees the package read-only), so without this every policy process of every run
    would compile them anew on a machine whose cache is cold. Synthetic measurements
    from two nodes, no world content."""
    key = (geometry.grid.shape[2] == 1, repr(belief_spec))
    if key in _WARMED:
        return
    from ..belief import belief_factory

    belief = belief_factory(belief_spec)(geometry)
    n = len(geometry.positions)
    rays = len(geometry.directions)
    for node in (0, min(1, n - 1)):
        ranges = np.full(rays, 0.9 * geometry.max_range, np.float32)
        hit = np.arange(rays) % 2 == 0
        belief.update(geometry.positions[node], geometry.rotations[node], geometry.directions, ranges, hit)
        belief.ig_nodes(np.arange(min(n, 4)))
    belief.ig(geometry.positions[:1], geometry.rotations[:1])
    _WARMED.add(key)


class IsolatedPolicy(Policy):
    """The harness side of an isolated policy: forwards `reset` and each `act` (with the
    measurements made since the last one) to the policy's process. Needs no belief here."""

    needs_belief = False
    clairvoyant = False

    def __init__(self, policy_spec, model_path, geometry: SensorGeometry, belief_spec, containment: Containment):
        self.params = None
        self.display_name = f"{policy_spec.label!r} (isolated)"
        self._start = (policy_spec, model_path, geometry, belief_spec)
        self._containment = containment
        if containment.sandbox:
            warm_belief_kernels(geometry, belief_spec)
        self._child = policy_process(policy_spec, model_path, containment)
        self._sent = 0
        self._deadline = None

    def _call(self, request, doing: str, t: int):
        limit = self._containment.step_seconds
        if self._deadline is not None:
            left = self._deadline - time.monotonic()
            if limit is None or left < limit:
                limit = max(left, 0.0)
                doing += f" (the episode's time limit, {self._containment.episode_seconds:g} s, is reached then)"
        try:
            return self._child.call(request, limit, doing)
        except ChildError as exc:
            if exc.fatal:
                self._child.kill()  # the next episode starts a fresh process
            raise PolicyFailure(f"policy {self.display_name}: {exc}" if exc.fatal else
                                f"policy {self.display_name} raised at step {t}: {exc}") from None

    def reset(self, rng, graph, problem) -> None:
        spec, model_path, geometry, belief_spec = self._start
        self._sent = 0
        episode = self._containment.episode_seconds
        self._deadline = None if episode is None else time.monotonic() + episode
        self._call(("reset", spec, model_path, geometry, belief_spec, rng, graph.start, problem.spec,
                    np.array(graph.distances)), "start an episode", 0)

    def act(self, obs: Observation, world=None) -> int:
        fresh = [(m.node, np.array(m.ranges), np.array(m.hit)) for m in obs.measurements[self._sent:]]
        self._sent = len(obs.measurements)
        action = self._call(("act", fresh, obs.t, obs.visited, obs.travel, np.array(obs.feasible)),
                            f"choose a node at step {obs.t}", obs.t)
        if isinstance(action, bool) or not isinstance(action, int):
            raise PolicyFailure(f"policy {self.display_name} answered {action!r:.80} at step {obs.t}, "
                                "not a node index")
        return action
