"""Policy processes forked from a prepared one: per worker and containment, one contained
process (the fork server: sandboxed like any policy process, or plain) imports the policy
side of the harness and the built-in policies a run names and loads their compiled
kernels, once; each policy process is then a fork of it, which starts in milliseconds
instead of the second an interpreter takes to import numba and load the kernels.

The fork server never imports a suite's plug-in modules (a policy process imports them
itself, after the fork, as before), never sees a world and holds a trained model's file
only while it forks the process that loads it. A forked child of a sandbox gets namespaces
of its own and drops every capability (`harness.containment.child.become_forked_child`), so policies
stay as far apart as in sandboxes of their own. Where that cannot be done (no nested user
namespaces), `available` is false and each policy process is a sandbox of its own."""

from __future__ import annotations

import gc
import os
import select
import shutil
import socket
import tempfile

import numpy as np

from ..containment.child import Server
from ..containment.limits import tmpfs_options
from ..containment.relay import relay_output
from ..containment.sandbox import Child, ChildError

SERVER = "harness.running.forkserver:ForkServer"


_WARMED: set = set()


def warm_belief_kernels(geometry, belief_spec, ig: bool = True) -> None:
    """Compile (or load) here, once per process and kind of grid, the belief's kernels a
    policy process will call: a sandboxed process cannot write the compiled-kernel cache
    (it sees the package read-only), so without this every policy process of every run
    would compile them anew on a machine whose cache is cold. Synthetic measurements
    from two nodes, no world content. Without `ig`, the update's kernels only (the
    warm-up's other process compiles the information gain's meanwhile)."""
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
        if ig:
            belief.ig_nodes(np.arange(min(n, 4)))
    if ig:
        belief.ig(geometry.positions[:1], geometry.rotations[:1])
        _WARMED.add(key)


def prepared_node_rays(geometry, belief_spec) -> None:
    """Build here the pose graph's rays (`harness.belief.node_rays`) a policy process's
    belief walks, as the belief itself would (the sequences; the index where the belief
    would build one), so that every policy process forked for this world inherits them
    instead of building them anew in each episode. Rays depend on the poses, the sensor
    and the grid only, never on the world; only the current pose graph's are kept."""
    from ..belief import belief_factory, node_rays
    from ..belief.occupancy import INDEX_MIN_RAYS

    node_rays.set_shared_bytes(0)  # the current pose graph's, whatever its size; no other
    rays = belief_factory(belief_spec)(geometry).node_rays
    rays.sequences()
    if rays.n_rays >= INDEX_MIN_RAYS or geometry.grid.shape[2] == 1:
        rays.index()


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

    def __init__(self, plugins, folders, sandbox: bool, timeout: float, limits=None):
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        try:  # its limits hold it and the episode's policy process forked from it (one at a time)
            self.child = Child(plugins, folders, (), sandbox, keep_fds=(theirs.fileno(),), label="policy processes",
                               limits=limits)
        finally:
            theirs_fd = theirs.fileno()
            theirs.close()
        self._socket = ours
        self._timeout = timeout
        self._geometry, self._policies, self._serves = (None, False), set(), set()  # what the server is prepared for
        self.ahead = 0  # policy processes handed out that were forked ahead of their episode
        try:
            self.child.call(SERVER, timeout, "start a fork server")
            self.available = bool(self.child.call(("start", theirs_fd, sandbox, tmpfs_options(limits)), timeout,
                                                  "start a fork server"))
        except ChildError:
            self.child.kill()
            self.available = False

    def alive(self) -> bool:
        return self.available and self.child.alive()

    def prepare(self, geometry, belief_spec, policy_ids, serves: str, rays: bool = False) -> None:
        """Load, in the server, what policy processes of this geometry and these policies
        use, and the module of `serves` ("module:function"), which they will serve with;
        with `rays`, the pose graph's rays their beliefs walk. Asked again for the same,
        it is not sent again."""
        from ..belief.node_rays import array_digest

        digest = None if geometry is None else (repr(geometry.grid), geometry.max_range, repr(belief_spec),
                                                array_digest(geometry.positions, geometry.rotations,
                                                             geometry.directions))
        fresh = [policy_id for policy_id in policy_ids if policy_id not in self._policies]
        known = digest == self._geometry[0] and (self._geometry[1] or not rays)
        if known and not fresh and serves in self._serves:
            return
        self.child.call(("prepare", None if known else geometry, belief_spec, fresh, serves, rays), self._timeout,
                        "prepare policy processes")
        self._policies.update(fresh)
        self._serves.add(serves)
        if not known:
            self._geometry = (digest, rays)

    def spawn(self, files=(), label: str = "policy") -> ForkedChild:
        """A new policy process holding read-only descriptors of `files`; `.files` maps
        each path to its descriptor there (a forked process sees no host path); each line
        of its output is shown prefixed with `label`."""
        requests_r, requests_w = os.pipe()
        replies_r, replies_w = os.pipe()
        errors_r, errors_w = os.pipe()
        opened = [os.open(path, os.O_RDONLY | os.O_CLOEXEC) for path in files]
        scratch = None if self.child.sandboxed else tempfile.mkdtemp(prefix="infogather-policy-")
        try:
            socket.send_fds(self._socket, [b"f"], [requests_r, replies_w, errors_w, *opened])
            pid, numbers, ahead = self.child.call(("fork", len(opened), [str(p) for p in files], scratch),
                                                  self._timeout, "fork a policy process")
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
        return child

    def kill(self, pid: int) -> None:
        try:
            self.child.call(("kill", pid), self._timeout, "end a policy process")
        except ChildError:
            self.child.kill()  # the sandbox, and every process in it, ends

    def close(self) -> None:
        self.child.hang_up()
        self._socket.close()
        self.child.close()


class ForkServer(Server):
    """The fork server's side, in its contained process. Requests: ("start", socket fd,
    sandboxed, its children's /tmp size option) -> whether forked children can be contained here; ("prepare", geometry,
    belief spec, policy ids, "module:function" the children serve with); ("fork", number of files, their host paths, scratch folder)
    with the child's three pipes and files sent over the socket -> [pid, {path: descriptor}, whether it was
    forked ahead];
    ("kill", pid)."""

    def __init__(self):
        import signal

        signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # forked children are reaped by the kernel
        self._socket = None
        self._sandboxed = False
        self._tmpfs = ""  # the size option of a forked child's private /tmp
        self._prepared = set()
        self._ready = None  # (pid, socket) of the process forked ahead of the next episode
        self._next = False  # whether to fork one once this reply is sent

    def on_start(self, socket_fd, sandboxed, tmpfs):
        self._socket = socket.socket(fileno=socket_fd)
        self._sandboxed, self._tmpfs = bool(sandboxed), str(tmpfs)
        return self._can_contain()

    def on_prepare(self, *args):
        return self._prepare(*args)

    def on_fork(self, *args):
        return self._fork(*args)

    def on_kill(self, pid):
        import signal

        try:
            os.kill(int(pid), signal.SIGKILL)
        except ProcessLookupError:
            pass

    def _can_contain(self) -> bool:
        """Whether a forked child can be contained here: a trial fork takes namespaces of
        its own, its private mounts, hides /proc and drops its capabilities."""
        if not self._sandboxed:
            return True
        import signal

        from ..containment.child import contain

        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
        try:
            pid = os.fork()
            if pid == 0:
                try:
                    contain()
                    os._exit(0)
                except BaseException:  # noqa: BLE001
                    os._exit(1)
            _, status = os.waitpid(pid, 0)
            return os.waitstatus_to_exitcode(status) == 0
        finally:
            signal.signal(signal.SIGCHLD, signal.SIG_IGN)

    def _prepare(self, geometry, belief_spec, policy_ids, serves, rays=False) -> None:
        import importlib

        if geometry is not None:  # a process forked ahead lacks this world's rays
            self._drop_ready()
        from .. import belief, registry  # noqa: F401  (what a policy's session builds)
        from ..contracts import problem  # noqa: F401
        from ..errors import HarnessError

        importlib.import_module(serves.split(":")[0])

        for policy_id in policy_ids:
            if ("policy", policy_id) in self._prepared:
                continue
            self._prepared.add(("policy", policy_id))
            try:
                cls = registry.resolve("policy", policy_id)  # a built-in's module; a plug-in's is not imported here
            except (HarnessError, KeyError, ImportError):
                continue
            if hasattr(cls, "warm_models"):  # a built-in learner's trained policies' modules and kernels
                cls.warm_models()
        if geometry is not None:
            warm_belief_kernels(geometry, belief_spec)
            if rays:
                prepared_node_rays(geometry, belief_spec)
        gc.freeze()  # what a fork inherits is not walked by its collector: fewer pages copied
        return None

    def _fork(self, n_files: int, paths: list, scratch):
        _, fds, _, _ = socket.recv_fds(self._socket, 16, 3 + n_files)
        if len(fds) != 3 + n_files:
            for fd in fds:
                os.close(fd)
            raise RuntimeError(f"received {len(fds)} descriptors, not {3 + n_files}")
        try:
            pid = self._handed(fds, scratch)
            handed = pid is not None
            if pid is None:
                from ..containment.child import become_forked_child  # before the fork: an import may start
                # threads, and a process with threads cannot enter a user namespace

                requests, replies, errors, *files = fds
                pid = os.fork()
                if pid == 0:
                    become_forked_child(requests, replies, errors, files, self._sandboxed, scratch, self._tmpfs)
        finally:
            for fd in fds:
                os.close(fd)
        self._next = True
        return [pid, {path: 3 + index for index, path in enumerate(paths)}, handed]

    def _handed(self, fds, scratch) -> int | None:
        """The pid of the process forked ahead (`after_reply`), now handed the episode's
        descriptors; None when there is none, or it is gone."""
        ready, self._ready = self._ready, None
        if ready is None:
            return None
        pid, link = ready
        try:
            socket.send_fds(link, [b"s" + (scratch or "").encode()], fds)  # a byte at least: a stream's
            # descriptors travel with data
            return pid
        except OSError:
            self.on_kill(pid)
            return None
        finally:
            link.close()

    def after_reply(self) -> None:
        """Once a policy process is handed out, fork the next one, which contains itself while
        the episode plays: the next episode's process is then ready when asked for."""
        if not self._next or self._ready is not None:
            return
        self._next = False
        from ..containment.child import await_episode

        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        pid = os.fork()
        if pid == 0:
            ours.close()
            await_episode(theirs.detach(), self._sandboxed, self._tmpfs)
        theirs.close()
        self._ready = (pid, ours)

    def _drop_ready(self) -> None:
        """Forget the process forked ahead: what it inherited is no longer what this server
        holds (it was prepared anew)."""
        ready, self._ready = self._ready, None
        if ready is not None:
            self.on_kill(ready[0])
            ready[1].close()
