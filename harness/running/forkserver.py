"""Policy processes forked from a prepared one: per worker and containment, one contained
process (the fork server: sandboxed like any policy process, or plain) imports the policy
side of the harness and the built-in policies a run names and loads their compiled
kernels, once; each policy process is then a fork of it, which starts in milliseconds
instead of the second an interpreter takes to import numba and load the kernels.

The shared fork servers never import a suite's plug-in modules, nor do the processes
forked from them (a built-in policy runs no plug-in code). A plug-in policy, one asking its
belief for a plug-in metric, and, in a suite with plug-ins, a built-in one that loads code
its parameters or model name (`preparation.needs_plugins`) has a server of its own, which
imports them once, with its policy's module and the metric's compiled kernel, for that
policy's processes only. A fork server never sees a world (only the current pose graph's
geometry, whose rays it builds) and holds a trained model's file
only while it forks the process that loads it. A forked child of a sandbox gets namespaces
of its own and drops every capability (`harness.containment.child.become_forked_child`), so policies
stay as far apart as in sandboxes of their own. Where that cannot be done (no nested user
namespaces), `available` is false and each policy process is a sandbox of its own.

This module is the harness's side; the server's own, in its contained process, is
`harness.running.fork_serving`, and what it prepares is `harness.running.preparation`."""

from __future__ import annotations

import os
import select
import shutil
import socket
import tempfile


from ..containment.limits import tmpfs_options
from ..containment.relay import relay_output
from ..containment.sandbox import Child, ChildError, widen_requests

SERVER = "harness.running.fork_serving:ForkServer"  # the server's side, in its contained process


class ForkedChild(Child):
    """A policy process forked by a fork server: the same protocol as `Child` over two pipes
    of its own; killed by its fork server (it lives in the server's namespaces)."""

    def __init__(self, server: "ForkServerProcess", pid: int, requests: int, replies: int, scratch: str | None):
        self.sandboxed = server.child.sandboxed
        self.process = None
        self._server, self._pid, self._scratch = server, pid, scratch
        self._in = os.fdopen(requests, "wb")
        self._out = replies
        self._closed = False
        self.geometry = None  # the geometry it holds from its server's preparation (it need not be sent it)

    def alive(self) -> bool:
        if self._closed:
            return False
        readable, _, _ = select.select([self._out], [], [], 0)
        return not readable  # nothing is owed between requests: readable means ended (or broke the protocol)

    def _gone(self, doing: str) -> ChildError:
        self.kill()
        return ChildError(f"its process ended when asked to {doing}", True)

    def kill(self) -> None:
        if not self._closed:
            self._server.kill(self._pid)
        self.close()

    def end(self) -> None:
        """End it once its episode is over: hung up, it exits by itself (it reads its
        requests' end); the kill that makes sure of it goes with its server's next request."""
        if not self._closed:
            self.hang_up()
            self._server.end(self._pid)
        self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.hang_up()
        try:
            os.close(self._out)
        except OSError:
            pass
        if self._scratch is not None:
            shutil.rmtree(self._scratch, ignore_errors=True)
            self._scratch = None


class ForkServerProcess:
    """The harness's side of one fork server."""

    def __init__(self, plugins, folders, sandbox: bool, timeout: float, limits=None, imports_plugins: bool = False):
        """`imports_plugins`: a server of one policy's own, which imports the suite's plug-ins
        `plugins` (its policy's module, the metrics it asks for) with its first preparation."""
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        try:  # its limits hold it and the episode's policy process forked from it (one at a time)
            self.child = Child(plugins, folders, (), sandbox, keep_fds=(theirs.fileno(),), label="policy processes",
                               limits=limits)
        finally:
            theirs_fd = theirs.fileno()
            theirs.close()
        self._socket = ours
        self._plugins = list(plugins) if imports_plugins else []
        self._timeout = timeout
        self._geometry, self._policies, self._serves = (None, False), set(), set()  # what the server is prepared for
        self._metrics = set()  # the sets of metric names whose plug-in kernels it compiled
        self.modules = set()  # the modules it imported for the models its processes load
        self.geometry = None  # the last geometry it was prepared for, which the processes it forks hold
        self.ahead = 0  # policy processes handed out that were forked ahead of their episode
        self._ended = []  # pids of hung-up policy processes, to kill with the next request
        try:
            self.child.call(SERVER, timeout, "start a fork server")
            self.available = bool(self.child.call(("start", theirs_fd, sandbox, tmpfs_options(limits)), timeout,
                                                  "start a fork server"))
        except ChildError:
            self.child.kill()
            self.available = False

    @property
    def imports_plugins(self) -> bool:
        """Whether its processes hold the suite's plug-ins (a server of one policy's own)."""
        return bool(self._plugins)

    def alive(self) -> bool:
        return self.available and self.child.alive()

    def prepare(self, geometry, belief_spec, policy_ids, serves: str, rays: bool = False, metrics=(),
                modules=()) -> None:
        """Load, in the server, what policy processes of this geometry and these policies
        use, and the module of `serves` ("module:function"), which they will serve with;
        with `rays`, the pose graph's rays their beliefs walk and the kernels of the plug-in
        metrics among the sets of names `metrics` (`preparation.warm_plugin_metrics`); and the
        `modules` a trained policy's model names from its parameters. Asked again for the
        same, it is not sent again."""
        from ..belief.node_rays import array_digest

        digest = None if geometry is None else (repr(geometry.grid), geometry.max_range, repr(belief_spec),
                                                tuple(geometry.image_shape),
                                                array_digest(geometry.positions, geometry.rotations,
                                                             geometry.directions))
        fresh = [policy_id for policy_id in policy_ids if policy_id not in self._policies]
        known = digest == self._geometry[0] and (self._geometry[1] or not rays)
        kernels = [tuple(names) for names in metrics if (repr(belief_spec), tuple(names)) not in self._metrics] \
            if rays else []
        imports = [module for module in modules if module not in self.modules]
        if not (known and not fresh and not kernels and not imports and serves in self._serves):
            self._call(("prepare", None if known else geometry, belief_spec, fresh, serves, rays, kernels,
                        self._plugins, imports), "prepare policy processes")
            self._policies.update(fresh)
            self.modules.update(imports)
            self._metrics.update((repr(belief_spec), names) for names in kernels)
            self._serves.add(serves)
            if not known:
                self._geometry = (digest, rays)
        if geometry is not None:  # the server holds it (or one equal to it) now
            self.geometry = geometry

    def spawn(self, files=(), label: str = "policy") -> ForkedChild:
        """A new policy process holding read-only descriptors of `files`; `.files` maps
        each path to its descriptor there (a forked process sees no host path); each line
        of its output is shown prefixed with `label`."""
        requests_r, requests_w = os.pipe()
        widen_requests(requests_w)
        replies_r, replies_w = os.pipe()
        errors_r, errors_w = os.pipe()
        opened = [os.open(path, os.O_RDONLY | os.O_CLOEXEC) for path in files]
        scratch = None if self.child.sandboxed else tempfile.mkdtemp(prefix="infogather-policy-")
        try:
            socket.send_fds(self._socket, [b"f"], [requests_r, replies_w, errors_w, *opened])
            pid, numbers, ahead = self._call(("fork", len(opened), [str(p) for p in files], scratch),
                                             "fork a policy process")
            self.ahead += bool(ahead)
        except (ChildError, OSError):
            for fd in (requests_w, replies_r, errors_r):
                os.close(fd)
            if scratch is not None:
                shutil.rmtree(scratch, ignore_errors=True)
            raise
        finally:
            for fd in (requests_r, replies_w, errors_w, *opened):
                os.close(fd)
        relay_output(errors_r, label)
        child = ForkedChild(self, int(pid), requests_w, replies_r, scratch)
        child.files = {str(path): int(fd) for path, fd in numbers.items()}
        child.geometry = self.geometry
        return child

    def kill(self, pid: int) -> None:
        try:
            self._call(("kill", pid), "end a policy process")
        except ChildError:
            self.child.kill()  # the sandbox, and every process in it, ends

    def end(self, pid: int) -> None:
        """Kill the hung-up policy process `pid` with the next request (no round trip now)."""
        self._ended.append(pid)

    def _call(self, request, doing: str):
        """The reply to `request` (None: none), sent after the kills of the processes ended
        since the last request."""
        asked = [(("kill", pid), "end a policy process") for pid in self._ended]
        self._ended = []
        if request is not None:
            asked.append((request, doing))
        replies = self.child.calls([r for r, _ in asked], self._timeout, [d for _, d in asked]) if asked else []
        return replies[-1] if request is not None else None

    def flush(self) -> None:
        """Kill now the policy processes ended since the last request (one still busy when
        it was hung up, say); before the server is hung up."""
        if self._ended and self.child.alive():
            try:
                self._call(None, "")
            except ChildError:
                self.child.kill()

    def close(self) -> None:
        self.flush()
        self.child.hang_up()
        self._socket.close()
        self.child.close()
