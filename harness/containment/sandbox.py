"""A contained child process for code the harness does not trust (a policy, a plug-in
module being described): `Child` starts it, sends it requests (pickled: the harness is
trusted) and reads its replies in a fixed, non-executable format (length-prefixed JSON:
numbers, strings, lists; never a pickle), with a time limit on every reply.

Where Debian's `bwrap` (bubblewrap) can run, the child lives in its own PID, mount, IPC,
UTS and network namespaces as an unprivileged user with no capabilities; it sees read-only
binds of the interpreter, the installed packages, this project's policy-side packages and
the named plug-in modules (and a model file when it loads one), a private /tmp, and
nothing else: no results folder, no instance cache, no suite file, no harness /proc, no
network. Elsewhere it is a plain child process (the run says so). Either way it starts in
isolated mode (`python -I`: no PYTHONPATH, no user site, no script folder) with the
standard library first and plug-in folders last on its path, in an emptied environment."""

from __future__ import annotations

import fcntl
import json
import os
import select
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .bwrap import _AS_NOBODY, _bwrap_args, package_roots, plugin_files
from .limits import ResourceLimits, enter_cgroup_command, pids_cgroup, remove_cgroup
from .relay import relay_output

MAX_REPLY = 1 << 20  # bytes: a reply is a node index or a short description
STARTUP_SECONDS = 300.0  # a contained child's start and imports (a cold numba cache compiles)
_KEPT_ENV = ("LANG", "LC_ALL", "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "NUMBA_THREADING_LAYER", "NUMBA_NUM_THREADS",
             "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


REQUEST_PIPE_BYTES = 1 << 20  # what a request pipe holds: a 3D depth scan's step (200 KB and more) in one write


def widen_requests(fd: int) -> None:
    """Let the pipe whose write end is `fd` hold `REQUEST_PIPE_BYTES` (a pipe holds 64 KiB:
    a larger request waits for the child's reads, chunk after chunk); where the system
    refuses (the user's pipe quota is spent), it stays as it is."""
    try:
        fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, REQUEST_PIPE_BYTES)
    except OSError:
        pass


class ChildError(RuntimeError):
    """The child failed: it raised (`remote` True, its message), ended, hung or broke the
    protocol. `fatal` means the process is gone or unusable and was killed."""

    def __init__(self, message: str, fatal: bool, detail: str = ""):
        super().__init__(message)
        self.fatal = fatal
        self.detail = detail


_BOOTSTRAP = """
import os, shutil, sys
for src, dst in {copies!r}:
    for name in os.listdir(src):
        shutil.copy2(os.path.join(src, name), dst)
sys.path[:0] = {front!r}
sys.path += {extra!r}
from harness.containment.limits import ResourceLimits, apply_in_child
apply_in_child({limits!r}, {in_cgroup!r})
from harness.containment import child, namespaces
namespaces.CACHE_COPIES = {copies!r}
child.child_main()
sys.stderr.flush()
os._exit(0)
"""


class Child:
    """One contained child process. `call(request, timeout)` returns its reply (a JSON
    value) or raises `ChildError`."""

    def __init__(self, plugins=(), folders=(), files=(), sandbox: bool = True, keep_fds=(), writable=(),
                 label: str = "plug-in", limits: ResourceLimits | None = None):
        """`files`: files or folders the child sees read-only; `writable`: folders it may
        write (a sandbox sees nothing else of the host's but the system and the packages);
        `label`: what each line of its output is prefixed with; `limits`: its resources'."""
        self.sandboxed = sandbox
        self._scratch = None  # a plain child's working folder (a sandbox has its own /tmp)
        env = {k: os.environ[k] for k in _KEPT_ENV if k in os.environ}
        env.update(HOME="/tmp", PATH="/usr/bin:/bin", PYTHONHASHSEED="0")
        if "numba" in sys.modules:  # the child's kernels get this thread's budget (and its variant: harness.compiled)
            env["NUMBA_NUM_THREADS"] = str(sys.modules["numba"].get_num_threads())
        unprivileged = sandbox and os.geteuid() == 0
        self._cgroup = pids_cgroup(limits.tasks if limits is not None else None)
        shown = plugin_files(plugins, folders)
        # a sandbox never holds host privileges: as root, its process becomes NOBODY, so a file only
        # root may read (a model, written 0600) is handed to it open (`self.files`)
        handed = [Path(f) for f in files if unprivileged and Path(f).is_file()]
        self.files = {str(f): os.open(f, os.O_RDONLY) for f in handed}
        if sandbox:
            args, copies = _bwrap_args(shown, [Path(f) for f in files if Path(f) not in handed],
                                       [Path(f) for f in writable], limits.tmp_bytes if limits is not None else None)
            args += [arg for k, v in env.items() for arg in ("--setenv", k, v)]
            extra, cwd = ["/plugins"], "/"
        else:
            args, copies = [], []
            extra = list(dict.fromkeys([*map(str, folders), *(str(p.parent) for p in shown)]))
            cwd = self._scratch = tempfile.mkdtemp(prefix="infogather-policy-")
        command = [sys.executable, "-I", "-c", _BOOTSTRAP.format(copies=copies, front=package_roots(), extra=extra,
                                                                limits=limits,
                                                                in_cgroup=self._cgroup is not None)]
        if unprivileged:
            command = [*_AS_NOBODY, *command]
        passed = (*keep_fds, *self.files.values())  # what the child keeps (a fork server's socket, a model)
        if sandbox:  # bwrap reads its options from a pipe: its /proc/1/cmdline names no host path
            read, write = os.pipe()
            os.write(write, b"".join(arg.encode() + b"\0" for arg in args[1:]))
            os.close(write)
            command, passed, env = [args[0], "--args", str(read), *command], (read, *passed), {}
        if self._cgroup is not None:
            command = enter_cgroup_command(self._cgroup, command)
        errors_r, errors_w = os.pipe()
        try:
            self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=errors_w,
                                            env=env, cwd=cwd, start_new_session=True, pass_fds=passed)
        except BaseException:
            os.close(errors_r)
            raise
        finally:
            for fd in (errors_w, *self.files.values(), *(passed[:1] if sandbox else ())):
                os.close(fd)
        relay_output(errors_r, label)
        widen_requests(self.process.stdin.fileno())
        self._in = self.process.stdin
        self._out = self.process.stdout.fileno()

    def alive(self) -> bool:
        return self.process.poll() is None

    def call(self, request, timeout: float | None = None, doing: str = "reply"):
        return self.calls([request], timeout, [doing])[0]

    def calls(self, requests: list, timeout: float | None = None, doings: list | None = None) -> list:
        """The replies to `requests`, all sent before the first reply is read (small
        requests with small replies: what a pipe holds), within one time limit; the first
        error raised once every reply is in (`doings`: what each request asks, for messages)."""
        import pickle

        doings = doings or ["reply"] * len(requests)
        deadline = None if timeout is None else time.monotonic() + timeout
        data = b"".join(struct.pack("<Q", len(d)) + d for d in
                        (pickle.dumps(r, protocol=pickle.HIGHEST_PROTOCOL) for r in requests))
        self._write(data, deadline, doings[0], timeout)
        replies, failed = [], None
        for doing in doings:
            try:
                replies.append(self._reply(deadline, doing, timeout))
            except ChildError as exc:
                if exc.fatal:
                    raise
                failed = failed or exc
                replies.append(None)
        if failed is not None:
            raise failed
        return replies

    def _reply(self, deadline, doing: str, timeout):
        header = self._read(8, deadline, doing, timeout)
        (size,) = struct.unpack("<Q", header)
        if size > MAX_REPLY:
            self.kill()
            raise ChildError(f"sent a reply of {size} bytes (at most {MAX_REPLY}) when asked to {doing}", True)
        try:
            reply = json.loads(self._read(size, deadline, doing, timeout).decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            self.kill()
            raise ChildError(f"sent a malformed reply when asked to {doing}", True) from None
        if not (isinstance(reply, list) and len(reply) == 3 and reply[0] in ("ok", "error")):
            self.kill()
            raise ChildError(f"sent a malformed reply when asked to {doing}", True)
        if reply[0] == "error":
            raise ChildError(str(reply[1]), False, str(reply[2]))
        return reply[1]

    def _write(self, data: bytes, deadline, doing: str, timeout) -> None:
        """Send a request within the call's time limit: a child that stops reading its pipe
        (a full pipe, `REQUEST_PIPE_BYTES`) is killed at the deadline, as one that stops replying."""
        try:
            fd = self._in.fileno()
        except ValueError:  # closed
            raise self._gone(doing) from None
        os.set_blocking(fd, False)
        view = memoryview(data)
        while view:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            _, ready, _ = select.select([], [fd], [], wait)
            if not ready:
                self.kill()
                raise ChildError(f"did not read its request within its time limit ({timeout:g} s) when asked to "
                                 f"{doing}", True)
            try:
                view = view[os.write(fd, view[: 1 << 16]):]
            except BlockingIOError:
                continue
            except OSError:
                raise self._gone(doing) from None

    def _read(self, size: int, deadline, doing: str, timeout) -> bytes:
        chunks, got = [], 0
        while got < size:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            ready, _, _ = select.select([self._out], [], [], wait)
            if not ready:
                self.kill()
                raise ChildError(f"took longer than its time limit ({timeout:g} s) to {doing}", True)
            chunk = os.read(self._out, min(size - got, 1 << 16))
            if not chunk:
                raise self._gone(doing)
            chunks.append(chunk)
            got += len(chunk)
        return b"".join(chunks)

    def _gone(self, doing: str) -> ChildError:
        self.kill()
        code = self.process.returncode
        return ChildError(f"its process ended (exit code {code}) when asked to {doing}", True)

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        remove_cgroup(self._cgroup)
        for stream in (self.process.stdin, self.process.stdout):
            try:
                stream.close()
            except OSError:
                pass
        if self._scratch is not None:
            shutil.rmtree(self._scratch, ignore_errors=True)
            self._scratch = None

    def end(self) -> None:
        """End it once its work is done (a process of its own: killed now)."""
        self.kill()

    def hang_up(self) -> None:
        """Close its request pipe: it ends at once (a child exits when its requests end)."""
        try:
            self._in.close()
        except OSError:
            pass

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                self._in.close()
                self.process.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.kill()
