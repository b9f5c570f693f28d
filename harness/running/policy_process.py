"""The policy process's side of isolation: started by `harness.containment.sandbox.Child` with
`"harness.running.policy_process:PolicyServer"`, it imports the suite's plug-in modules
itself, builds the policy (or loads the trained one) and its own belief from the
measurements it is sent, and answers each step with a node index."""

from __future__ import annotations

import sys

import numpy as np
import numpy.random  # noqa: F401 (with the grid's module below: what a reset request's rng and geometry
# unpickle with, imported here, in the fork server, once; else every episode's process imports them: 15-20 ms)

from ..containment.child import Server
from ..contracts.policy import GraphView, Measurement, Observation
from ..sensing import voxels  # noqa: F401
from .policies import make_policy


PASSED_FILES: dict = {}  # in a forked policy process: a model's host path -> the descriptor it holds of it


class _Session:
    """One episode: the policy, its graph, problem and own belief."""

    def __init__(self, spec, model_path, geometry, belief_spec, rng, start, problem_spec, distances):
        from ..contracts.problem import Problem
        from .preparation import fresh_belief, prepared_geometry

        self.policy = make_policy(spec, model_path, PASSED_FILES.get(model_path))
        if geometry is None:  # the one its fork server was prepared with
            geometry = prepared_geometry()
        belief = _belief() if self.policy.needs_belief or "harness.belief" in sys.modules else None
        if belief is not None:
            belief.scans.clear()  # no marks of an earlier episode's measurements stay here
        distances = np.array(distances, dtype=np.float64)
        distances.setflags(write=False)
        self.graph = GraphView(geometry.positions, geometry.rotations, distances, int(start))
        self.problem = Problem(problem_spec, distances)
        self.geometry = geometry
        self.belief = fresh_belief(geometry, belief_spec) if self.policy.needs_belief else None
        self.measurements = []
        self.policy.reset(rng, self.graph, self.problem)

    def act(self, fresh, t, visited, travel, feasible) -> int:
        for node, ranges, hit, packed in fresh:
            self.measurements.append(Measurement(int(node), ranges, hit))
            if self.belief is None:
                continue
            if packed is not None and hasattr(self.belief, "integrate_packed"):  # the harness traversed its rays
                self.belief.integrate_packed(packed)
            else:
                self.belief.update(self.graph.positions[node], self.graph.rotations[node], self.geometry.directions,
                                   ranges, hit)
        obs = Observation(t=t, horizon=self.problem.horizon, budget=self.problem.budget, visited=tuple(visited),
                          travel=travel, feasible=feasible, graph=self.graph, directions=self.geometry.directions,
                          max_range=self.geometry.max_range, measurements=tuple(self.measurements),
                          belief=self.belief, image_shape=tuple(self.geometry.image_shape))
        action = self.policy.act(obs)
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
            raise TypeError(f"policy {type(self.policy).__name__} returned {action!r:.80} ({type(action).__name__}) "
                            f"at step {t}, not a node index (int)")
        return int(action)


POLICY_RAYS_BYTES = 64 * 2**20  # a policy process's pose-graph rays (the current world's stays, whatever its size)
POLICY_SCAN_BYTES = 16 * 2**20  # and its cached scan marks


def _belief():
    """`harness.belief`, imported where this process's policy keeps a belief or where
    something it imported holds the belief already (numba and the compiled kernels come
    with it: a belief-free policy's process does without them), its caches sized for one
    episode's process: the caches that pay across a worker's episodes would only hold
    memory here."""
    from .. import belief
    from ..belief import node_rays, scans

    node_rays.set_shared_bytes(POLICY_RAYS_BYTES)
    scans.set_cache_bytes(POLICY_SCAN_BYTES)
    return belief


class PolicyServer(Server):
    """Requests: ("files", {path: descriptor}) and ("plugins", modules) once, then
    ("reset", ...) per episode and ("act", ...) per step."""

    def __init__(self):
        self.session = None

    def on_plugins(self, modules):
        from .. import registry

        registry.import_plugins(modules)

    def on_files(self, descriptors):  # a forked process's model: its host path -> the descriptor it holds of it
        PASSED_FILES.update(descriptors)

    def on_reset(self, *args):
        self.session = None
        self.session = _Session(*args)

    def on_act(self, *args):
        if self.session is None:
            raise ValueError("unexpected request 'act' before 'reset'")
        return self.session.act(*args)
