"""Policy isolation (`isolation: process` or `sandbox`): every episode of a non-clairvoyant
policy runs in a fresh process of its own, ended with it, that receives only what the
observation holds: the pose graph geometry, the sensor geometry, the problem, the state and
each measurement once it is made. It builds its own
belief from those measurements (the same code, so the same numbers) and answers each step
with a node index in a format that cannot execute code here (`harness.containment.sandbox`). Nothing
of the harness's memory (instance, world, store) exists in that process; with the sandbox
(bubblewrap) it cannot see the results folder, the instance cache, the suite file, the
harness's /proc or the network either. Every exchange has a time limit, and so has the
episode; its resources are bounded (`harness.containment.limits`)."""

from __future__ import annotations

import atexit
import sys
import time
from collections import Counter, OrderedDict
from dataclasses import dataclass

import numpy as np

from ..containment.limits import ResourceLimits
from ..contracts.policy import Observation, Policy
from ..containment.sandbox import STARTUP_SECONDS, Child, ChildError
from . import forkserver
from .preparation import (SensorGeometry, metric_sets, model_modules, needs_plugins, sensor_geometry,  # noqa: F401 (the
                          warm_belief_kernels)  # geometry a policy process is sent, named here too)

POLICY_SERVER = "harness.running.policy_process:PolicyServer"  # what a policy process serves with
USE_FORK_SERVER = True   # False: every policy process starts as a process of its own (benchmarks and tests compare)
BELIEF_FREE = object()  # the server of the built-in policies that keep no belief (`fork_server`)


@dataclass(frozen=True)
class Containment:
    """How policy processes are started: `sandbox` under bubblewrap, else a plain process;
    the suite's plug-in modules and the folders they are found in; the time limits."""

    sandbox: bool
    plugins: tuple = ()
    folders: tuple = ()
    step_seconds: float | None = None
    episode_seconds: float | None = None
    limits: ResourceLimits | None = None  # memory, /tmp, tasks (harness.containment.limits)
    rays: bool = False  # a policy of the run keeps a belief: fork servers load its kernels, build each pose graph's rays


def containment(resolved):
    """How the suite's isolated policies run (None: in-process): sandboxed where bubblewrap
    can run (`harness.spec.suite.plugin_set` says once when it cannot, and refuses `isolation:
    sandbox` there)."""
    from .. import registry
    from ..containment.bwrap import bwrap_status

    suite = resolved.suite
    if suite.isolation == "none":
        return None
    return Containment(sandbox=bwrap_status()[0], plugins=tuple(suite.plugins), folders=tuple(registry.plugin_dirs()),
                       step_seconds=suite.limits.step_seconds, episode_seconds=suite.limits.episode_seconds,
                       limits=ResourceLimits.from_spec(suite.limits),
                       rays=any(keeps_belief(registry.resolve("policy", p.id)) for p in suite.policies))


def keeps_belief(cls) -> bool:
    """Whether a policy class keeps a belief in its process (a learner's trained policy does)."""
    from ..contracts.learner import is_learner

    return getattr(cls, "needs_belief", False) is True or is_learner(cls)


class PolicyFailure(RuntimeError):
    """An isolated policy raised, ended its process, hung past a time limit or broke the protocol."""


_PROCESSES: dict = {}  # id -> a policy process of an episode under way here
STARTED: Counter = Counter()  # policy processes started here, by kind (ForkedChild or Child)
_KEPT: "OrderedDict[tuple, Child]" = OrderedDict()  # built-in memoizing policies' processes (`kept_policy_process`)
MAX_KEPT = 8
_SERVERS: dict = {}  # repr(containment) -> this process's fork server for it (None: not available)
_RETIRED: list = []  # fork servers no longer forked from, whose children still run


def close_policy_processes() -> None:
    """Close this process's policy processes and fork servers (at the end of a run's
    episodes; a worker's end their own way: a sandboxed one dies with its parent, a plain
    one sees its pipe close). All are told at once, then each is waited for."""
    children = list(_PROCESSES.values())
    _PROCESSES.clear()
    _KEPT.clear()
    servers = [server for server in _SERVERS.values() if server is not None] + _RETIRED
    _SERVERS.clear()
    _RETIRED.clear()
    for server in servers:
        server.flush()
    for process in (*children, *(server.child for server in servers)):
        process.hang_up()
    for process in (*children, *servers):
        process.close()


atexit.register(close_policy_processes)


def _server_key(containment: Containment, policy=None) -> str:
    return repr(containment) if policy is None else f"{containment!r} " + (
        "without a belief" if policy is BELIEF_FREE else f"for {policy}")


def fork_server(containment: Containment, policy: str | None = None):
    """This worker's fork server for `containment`, started on first use; None where policy
    processes cannot be forked contained (each then starts as a process of its own). With
    `policy` (the label of a policy running plug-in code, `preparation.needs_plugins`), a
    server of that policy's own, which imports the suite's plug-ins: they reach no other
    policy's processes; with `BELIEF_FREE`, the built-in belief-free policies' server, which
    never loads numba, a belief or a pose graph (43 MB resident, against 171 MB and more)."""
    if not USE_FORK_SERVER:
        return None
    key = _server_key(containment, policy)
    server = _SERVERS.get(key)
    if server is not None and server.alive():
        return server
    if key in _SERVERS and server is None:
        return None
    server = forkserver.ForkServerProcess(containment.plugins, containment.folders, containment.sandbox, STARTUP_SECONDS,
                                          containment.limits, imports_plugins=policy not in (None, BELIEF_FREE))
    _SERVERS[key] = server if server.available else None
    if not server.available:
        server.close()
        return None
    return server


def _started(child, containment: Containment, plugins: bool):
    """`child`, once it serves policies, holds its model's files and, where its policy runs
    plug-in code (`plugins`), has imported the suite's plug-ins (asked at once, answered in turn)."""
    files = [(("files", child.files), "take its model")] if getattr(child, "files", None) else []
    modules = list(containment.plugins) if plugins else []
    asked = [(POLICY_SERVER, "start"), *files, (("plugins", modules), "import its plug-ins")]
    child.calls([request for request, _ in asked], STARTUP_SECONDS, [doing for _, doing in asked])
    return child


def _forked(server, spec, files, containment: Containment, geometry, belief_spec, rays: bool, metrics):
    """A started policy process forked from `server`, or what stopped it (its error, a broken socket)."""
    child = None
    try:
        server.prepare(geometry, belief_spec, [spec.id], POLICY_SERVER, rays, metrics, model_modules(spec))
        child = server.spawn(files, f"policy {spec.label!r}")
        return _started(child, containment, server.imports_plugins)
    except (ChildError, OSError) as exc:
        if child is not None:
            child.kill()
        return exc


def policy_process(spec, model_path, containment: Containment, geometry=None, belief_spec=None,
                   rays: bool = False) -> Child:
    """A new process for one episode of the policy `spec` (with its model): forked from
    this worker's fork server (prepared, with `rays`, for `geometry`'s belief kernels and its
    pose graph's rays, which a policy keeping a belief uses) where it can be, else a process of
    its own. A forked process that fails to start where a process of its own starts retires
    the fork server: later policy processes start on their own. Nothing of an earlier episode
    is in it: no policy state reaches another world, nor depends on a worker's earlier episodes."""
    from .. import registry

    files = [model_path] if model_path else []
    metrics = metric_sets(spec)  # plug-in metrics its belief is asked for: compiled in its server
    dedicated = spec.label if needs_plugins(spec, metrics, bool(containment.plugins)) else None  # a server of its
    # own imports the suite's plug-ins; no other policy's process imports one
    free = not (dedicated or keeps_belief(registry.resolve("policy", spec.id)))
    kind = BELIEF_FREE if free else dedicated  # which of the worker's fork servers
    server = fork_server(containment, kind)
    rays = (rays or containment.rays) and not free  # built with the world's first episode, whichever policy plays it
    child = _forked(server, spec, files, containment, None if free else geometry, belief_spec, rays, metrics) \
        if server is not None else None  # belief-free: sent its geometry, so forked ahead whatever the world
    if not isinstance(child, Child):  # None (no fork server) or the forked process's error
        forked_error, child = child, None
        try:
            child = _started(Child(containment.plugins, containment.folders, files, containment.sandbox,
                                   label=f"policy {spec.label!r}", limits=containment.limits), containment, bool(dedicated))
        except ChildError as exc:
            if child is not None:
                child.kill()
            raise PolicyFailure(f"policy {spec.label!r} (isolated): {exc}") from None
        if forked_error is not None:
            print(f"policy processes: a forked one did not start ({forked_error}); each starts on its own from "
                  "here", file=sys.stderr, flush=True)
            _RETIRED.append(server)  # its running children stay up until the run's end
            _SERVERS[_server_key(containment, kind)] = None
    STARTED[type(child).__name__] += 1
    _PROCESSES[id(child)] = child
    return child


def end_policy_process(child: Child) -> None:
    """End an episode's policy process."""
    _PROCESSES.pop(id(child), None)
    child.end()


def kept_policy_process(spec, model_path, containment: Containment, geometry=None, belief_spec=None,
                        rays: bool = False) -> Child:
    """A built-in memoizing policy's process (`Policy.reuses_process`), kept across this
    worker's episodes of that policy and model; started like any other where none runs."""
    key = (spec.model_dump_json(), model_path, repr(containment))
    child = _KEPT.get(key)
    if child is not None and child.alive():
        _KEPT.move_to_end(key)
        return child
    child = policy_process(spec, model_path, containment, geometry, belief_spec, rays)
    _KEPT[key] = child
    while len(_KEPT) > MAX_KEPT:
        end_policy_process(_KEPT.popitem(last=False)[1])
    return child


class IsolatedPolicy(Policy):
    """The harness side of an isolated policy: each `reset` starts a fresh policy process
    for the episode (ended by `close`, or by the next `reset`), and each `act` forwards the
    measurements made since the last one. Needs no belief here."""

    needs_belief = False
    clairvoyant = False

    def __init__(self, policy_spec, model_path, geometry: SensorGeometry, belief_spec, containment: Containment,
                 with_marks: bool = False, kept: bool = False):
        """`with_marks`: the policy keeps a belief, so each measurement is sent with its
        belief marks (made here, once per world, instead of in every episode's process);
        `kept`: a built-in memoizing policy, whose process is kept across episodes."""
        self.params = None
        self._with_marks, self._kept = with_marks, kept
        self.display_name = f"{policy_spec.label!r} (isolated)"
        self._start = (policy_spec, model_path, geometry, belief_spec)
        self._containment = containment
        if containment.sandbox:
            warm_belief_kernels(geometry, belief_spec)
        self._child = None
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
                end_policy_process(self._child)  # a kept one too: the next episode starts a fresh process
                self._child = None
            raise PolicyFailure(f"policy {self.display_name}: {exc}" if exc.fatal else
                                f"policy {self.display_name} raised at step {t}: {exc}") from None

    def reset(self, rng, graph, problem) -> None:
        spec, model_path, geometry, belief_spec = self._start
        self.close()
        start = kept_policy_process if self._kept else policy_process
        self._child = start(spec, model_path, self._containment, geometry, belief_spec, self._with_marks)
        self._sent = 0
        episode = self._containment.episode_seconds
        self._deadline = None if episode is None else time.monotonic() + episode
        held = getattr(self._child, "geometry", None) is geometry  # forked from a server prepared with it
        self._call(("reset", spec, model_path, None if held else geometry, belief_spec, rng, graph.start,
                    problem.spec, np.array(graph.distances)), "start an episode", 0)

    def _marks(self, measurement):
        """The measurement's packed belief marks, traversed here once per world and kept
        (`belief.scans.packed_marks`: the policies that play a world share them), or None."""
        if not self._with_marks:
            return None
        from ..belief.occupancy import scan_ends
        from ..belief.scans import packed_marks

        geometry = self._start[2]
        origin = geometry.positions[measurement.node]
        ends = scan_ends(origin, geometry.rotations[measurement.node], geometry.directions, measurement.ranges)
        grid = geometry.grid
        return packed_marks(origin, ends, measurement.hit, np.asarray(grid.lo, float), grid.voxel_size,
                            np.asarray(grid.shape, np.int64))

    def act(self, obs: Observation, world=None) -> int:
        if self._child is None:
            raise PolicyFailure(f"policy {self.display_name}: asked to act before its episode started")
        fresh = [(m.node, np.array(m.ranges), np.array(m.hit), self._marks(m)) for m in obs.measurements[self._sent:]]
        self._sent = len(obs.measurements)
        action = self._call(("act", fresh, obs.t, obs.visited, obs.travel, np.array(obs.feasible)),
                            f"choose a node at step {obs.t}", obs.t)
        if isinstance(action, bool) or not isinstance(action, int):
            raise PolicyFailure(f"policy {self.display_name} answered {action!r:.80} at step {obs.t}, "
                                "not a node index")
        return action

    def close(self) -> None:
        """End this episode's policy process, if one runs (a kept one stays for the next)."""
        if self._child is not None and not self._kept:
            end_policy_process(self._child)
        self._child = None
