"""Policy isolation (`isolation: process`): a non-clairvoyant policy runs in a separate
Python process that receives only what the observation holds — the pose graph geometry,
the sensor geometry, the problem, the state and each measurement once it is made —
serialised over a pipe. It builds its own belief from those measurements (the same code,
so the same numbers). Nothing of the harness's memory (instance, world, store) exists in
that process, so walking the interpreter's stack or `gc.get_objects()` finds nothing.

What it does not cover: a policy can still read files (the instance cache included) or
open sockets; the cache folder is not named in its arguments or environment, but a
determined plug-in could search the disk. Run untrusted policies in a container for that.

One server process per worker, started on first use and reused across episodes."""

from __future__ import annotations

import atexit
import os
import pickle
import struct
import subprocess
import sys
from dataclasses import dataclass

import numpy as np

from ..policy import GraphView, Measurement, Observation, Policy

_ENV_DROP = ("INFOGATHER_CACHE", "PYTEST_CURRENT_TEST")


@dataclass(frozen=True)
class SensorGeometry:
    """What a belief needs besides measurements: known to the robot before it moves."""

    grid: object
    directions: np.ndarray
    image_shape: tuple
    max_range: float
    positions: np.ndarray
    rotations: np.ndarray


def _send(stream, message) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(struct.pack("<Q", len(data)))
    stream.write(data)
    stream.flush()


def _receive(stream):
    header = stream.read(8)
    if len(header) < 8:
        raise EOFError("the other side closed the pipe")
    (size,) = struct.unpack("<Q", header)
    return pickle.loads(stream.read(size))


class PolicyServer:
    """The child process of one worker; `call(message)` returns its reply."""

    def __init__(self, plugins: list[str]):
        env = {k: v for k, v in os.environ.items() if k not in _ENV_DROP}
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")]), *sys.path])
        self.process = subprocess.Popen(
            [sys.executable, "-c", "from harness.running.isolation import serve; serve()"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, cwd=os.path.expanduser("~") or "/")
        _send(self.process.stdin, ("plugins", list(plugins)))
        self._check(_receive(self.process.stdout))

    @staticmethod
    def _check(reply):
        if reply[0] == "error":
            raise RuntimeError(f"isolated policy: {reply[1]}")
        return reply[1]

    def call(self, message):
        _send(self.process.stdin, message)
        return self._check(_receive(self.process.stdout))

    def alive(self) -> bool:
        return self.process.poll() is None

    def close(self) -> None:
        if self.alive():
            try:
                self.process.stdin.close()
                self.process.wait(timeout=5)
            except Exception:
                self.process.kill()


_SERVER: PolicyServer | None = None


def server(plugins: list[str]) -> PolicyServer:
    """This worker's policy server (started, or restarted if it died)."""
    global _SERVER
    if _SERVER is None or not _SERVER.alive():
        _SERVER = PolicyServer(plugins)
        atexit.register(_SERVER.close)
    return _SERVER


class IsolatedPolicy(Policy):
    """The harness side of an isolated policy: forwards `reset` and each `act` (with the
    measurements made since the last one) to the server. Needs no belief here."""

    needs_belief = False
    clairvoyant = False

    def __init__(self, policy_spec, model_path, geometry: SensorGeometry, belief_spec, plugins):
        self.params = None
        self.display_name = f"{policy_spec.id!r} (isolated)"
        self._start = (policy_spec, model_path, geometry, belief_spec)
        self._server = server(plugins)
        self._sent = 0

    def reset(self, rng, graph, problem) -> None:
        spec, model_path, geometry, belief_spec = self._start
        self._sent = 0
        self._server.call(("reset", spec, model_path, geometry, belief_spec, rng, graph.start, problem.spec,
                           graph.distances))

    def act(self, obs: Observation, world=None) -> int:
        fresh = [(m.node, m.ranges, m.hit) for m in obs.measurements[self._sent:]]
        self._sent = len(obs.measurements)
        return self._server.call(("act", fresh, obs.t, obs.visited, obs.travel, obs.feasible))


class _Session:
    """The server side of one episode: the policy, its graph, problem and own belief."""

    def __init__(self, spec, model_path, geometry, belief_spec, rng, start, problem_spec, distances):
        from ..belief import belief_factory, scans
        from ..problem import Problem
        from .policies import make_policy

        scans.clear()  # no marks of another episode's measurements (perhaps another policy's) stay here
        self.policy = make_policy(spec, model_path)
        self.graph = GraphView(geometry.positions, geometry.rotations, distances, int(start))
        self.problem = Problem(problem_spec, distances)
        self.geometry = geometry
        self.belief = belief_factory(belief_spec)(geometry) if self.policy.needs_belief else None
        self.measurements = []
        self.policy.reset(rng, self.graph, self.problem)

    def act(self, fresh, t, visited, travel, feasible) -> int:
        for node, ranges, hit in fresh:
            self.measurements.append(Measurement(int(node), ranges, hit))
            if self.belief is not None:
                self.belief.update(self.graph.positions[node], self.graph.rotations[node], self.geometry.directions,
                                   ranges, hit)
        obs = Observation(t=t, horizon=self.problem.horizon, budget=self.problem.budget, visited=tuple(visited),
                          travel=travel, feasible=feasible, graph=self.graph, directions=self.geometry.directions,
                          max_range=self.geometry.max_range, measurements=tuple(self.measurements),
                          belief=self.belief)
        action = self.policy.act(obs)
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
            raise TypeError(f"policy {type(self.policy).__name__} returned {action!r:.80} ({type(action).__name__}) "
                            f"at step {t}, not a node index (int)")
        return int(action)


def serve() -> None:
    """The server's loop: one message in, one reply out, until the pipe closes."""
    import signal
    import traceback

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the harness's to handle: it stops this process
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # a policy's prints must not corrupt the pipe
    session = None
    while True:
        try:
            message = _receive(stdin)
        except (EOFError, OSError):  # the harness closed the pipe or went away
            return
        try:
            if message[0] == "plugins":
                from .. import registry

                registry.import_plugins(message[1])
                reply = None
            elif message[0] == "reset":
                session = _Session(*message[1:])
                reply = None
            else:
                reply = session.act(*message[1:])
            _send(stdout, ("ok", reply))
        except (BrokenPipeError, ConnectionResetError):
            return
        except Exception as exc:
            try:
                _send(stdout, ("error", f"{type(exc).__name__}: {exc}", traceback.format_exc()))
            except OSError:
                return
