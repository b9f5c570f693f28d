"""The fork server's side (`harness.running.forkserver`), in its contained process: it
prepares what policy processes load, forks each episode's process (one ahead of its
episode) and ends them when asked."""

from __future__ import annotations

import gc
import os
import socket

from ..containment.child import Server
from .preparation import (build_ahead, prepare_geometry, prepared_geometry, prepared_node_rays, warm_belief_kernels,
                          warm_plugin_metrics)


class ForkServer(Server):
    """The fork server's side, in its contained process. Requests: ("start", socket fd,
    sandboxed, its children's /tmp size option) -> whether forked children can be contained here; ("prepare", geometry,
    belief spec, policy ids, "module:function" the children serve with, whether a policy keeps a belief, the sets of
    metric names its policies ask for, the suite's plug-in modules, the modules their models name); ("fork", number of files, their host paths, scratch folder)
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

        from ..containment.namespaces import contain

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

    def _prepare(self, geometry, belief_spec, policy_ids, serves, rays=False, metrics=(), plugins=(),
                 modules=()) -> None:
        import importlib

        if geometry is not None:  # a process forked ahead lacks this world's rays
            self._drop_ready()
        from .. import registry  # noqa: F401  (what a policy's session builds)
        from ..contracts import problem  # noqa: F401
        from ..errors import HarnessError

        if rays:  # a policy keeping a belief: its session builds one (with numba and the kernels)
            from .. import belief  # noqa: F401
        if plugins:  # a server of one plug-in policy's own (`ForkServerProcess`): its module, its metrics
            import numba

            from ..containment.namespaces import before_plugins

            numba.get_num_threads()  # starts numba's threads, whose start's lock is shared memory of the harness's
            before_plugins()  # what the processes forked from here may share: nothing a plug-in made
            registry.import_plugins(plugins)

        importlib.import_module(serves.split(":")[0])

        for policy_id in policy_ids:
            if ("policy", policy_id) in self._prepared:
                continue
            self._prepared.add(("policy", policy_id))
            try:
                cls = registry.resolve("policy", policy_id)  # a built-in's module; a plug-in's where imported
            except (HarnessError, KeyError, ImportError):
                continue
            if hasattr(cls, "warm_models"):  # a built-in learner's trained policies' modules and kernels
                cls.warm_models()
        for module in modules:  # what a trained policy's model names from its suite parameters (a regressor)
            try:
                importlib.import_module(module)
            except Exception:  # noqa: BLE001: the episode's process imports it, and reports its failure
                pass
        if geometry is not None and rays:  # a policy of the run keeps a belief: its kernels and rays
            warm_belief_kernels(geometry, belief_spec)
            prepared_node_rays(geometry, belief_spec)
        if geometry is not None:
            prepare_geometry(geometry, belief_spec, rays)
        if metrics and rays and warm_plugin_metrics(prepared_geometry(), belief_spec, metrics):
            self._drop_ready()  # a plug-in metric's kernel, compiled here once, not in every episode's process:
            # the process forked ahead lacks it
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
        """Once a policy process is handed out, fork the next one, which contains itself and
        builds a fresh belief of the prepared geometry (`preparation.build_ahead`) while the
        episode plays: the next episode's process is then ready when asked for."""
        if not self._next or self._ready is not None:
            return
        self._next = False
        from ..containment.child import await_episode

        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        pid = os.fork()
        if pid == 0:
            ours.close()
            await_episode(theirs.detach(), self._sandboxed, self._tmpfs, build_ahead)
        theirs.close()
        self._ready = (pid, ours)

    def _drop_ready(self) -> None:
        """Forget the process forked ahead: what it inherited is no longer what this server
        holds (it was prepared anew)."""
        ready, self._ready = self._ready, None
        if ready is not None:
            self.on_kill(ready[0])
            ready[1].close()
