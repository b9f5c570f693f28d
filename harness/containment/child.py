"""The contained child's side of `harness.containment.sandbox`: its request loop (`child_main`), and
how a process forked from a prepared one (`harness.running.forkserver`) becomes a policy
process of its own (`become_forked_child`).

A forked child of a sandbox first gets namespaces of its own inside the sandbox's (user,
mount, PID, IPC, network, UTS): it cannot see, signal or trace its siblings, share their
/tmp, /dev/shm or compiled caches, or reach them over a socket; then it drops every
capability and cannot gain any (no new privileges, not dumpable); everything but its own
/tmp and /dev/shm is read-only, and its /proc is empty (`harness.containment.namespaces`).
Whatever a forked child holds besides its own two pipes and files is closed before a
request is read."""

from __future__ import annotations

import json
import os
import signal
import struct
import sys

from .namespaces import close_all_but, confine, own_namespaces, refuse_shared_memory


def become_forked_child(requests: int, replies: int, errors: int, files: list[int], sandboxed: bool,
                        scratch: str | None, tmpfs: str = "") -> None:
    """In a process just forked from a fork server: become a contained child serving on the
    pipes `requests` / `replies`, with `errors` as its standard error, keeping only them and
    `files` (moved to descriptors 3, 4, ...); never returns (a failure to contain it ends
    it, and the harness sees its pipe close)."""
    try:
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
        os.dup2(errors, 2)
        refuse_shared_memory()
        if sandboxed:
            own_namespaces()
        _take(requests, replies, files)
        if sandboxed:
            confine(tmpfs)
        _serve(scratch, sandboxed)
    except BaseException as exc:  # noqa: BLE001
        print(f"policy process: not started: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
    os._exit(0)


def await_episode(control: int, sandboxed: bool, tmpfs: str = "", meanwhile=None) -> None:
    """In a process forked from a fork server ahead of its episode: be contained first
    (namespaces, mounts, capabilities), holding nothing but the socket `control`, run
    `meanwhile()` (work the episode would otherwise wait for), then wait
    there for the episode's pipes and files (requests, replies, errors, *files, with "s"
    and the scratch folder's path as the message) and serve them as `become_forked_child` does;
    never returns. The fork server's end of `control` closing (it ended, or it dropped this
    process because it was prepared anew) ends it."""
    import socket

    try:
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
        refuse_shared_memory()
        if sandboxed:
            own_namespaces()
        close_all_but({2, control})
        if sandboxed:
            confine(tmpfs)
        if meanwhile is not None:
            try:
                meanwhile()
            except Exception:  # noqa: BLE001: the episode does the work itself, and reports its failure
                pass
        link = socket.socket(fileno=control)
        message, fds, _, _ = socket.recv_fds(link, 4096, 3 + 64)
        if len(fds) < 3:
            os._exit(0)
        link.close()
        requests, replies, errors, *files = fds
        os.dup2(errors, 2)
        os.close(errors)
        _take(requests, replies, files)
        _serve(message[1:].decode() or None, sandboxed)
    except BaseException as exc:  # noqa: BLE001
        print(f"policy process: not started: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
    os._exit(0)


def _take(requests: int, replies: int, files: list[int]) -> None:
    """The pipes at 0 and 1, the files at 3, 4, ... (where the fork server said they are),
    and nothing else but standard error."""
    moved = [os.dup(fd) for fd in (requests, replies, *files)]
    for fd in (requests, replies, *files):
        if fd > 2:
            os.close(fd)
    os.dup2(moved[0], 0)
    os.dup2(moved[1], 1)
    for index, fd in enumerate(moved[2:]):
        os.dup2(fd, 3 + index)
    keep = {0, 1, 2, *range(3, 3 + len(files))}
    for fd in moved:
        if fd not in keep:
            os.close(fd)
    if os.path.isdir("/proc/self/fd"):  # not yet hidden (once it is, nothing else is open here)
        close_all_but(keep)


def _serve(scratch: str | None, sandboxed: bool) -> None:
    if scratch is not None or sandboxed:
        os.chdir(scratch or "/tmp")  # a sandbox's: its own /tmp, not the one it was forked in
    child_main()
    sys.stderr.flush()


class Server:
    """The base of a contained child's request handler (what `child_main` serves with): a
    request is (kind, *args), answered by the method `on_<kind>`; any other is refused."""

    def __call__(self, request):
        kind, args = request[0], request[1:]
        handler = getattr(self, f"on_{kind}", None) if isinstance(kind, str) else None
        if handler is None:
            raise ValueError(f"unexpected request {kind!r}")
        return handler(*args)


def child_main() -> None:
    """The child's loop: the first request names the server (`"module:function"`), which
    then takes each request and returns a JSON value. The pipes move to private
    descriptors first, so a plug-in's prints and raw writes to fd 1 go to stderr, and
    whatever it raises, exits with or interrupts is an error reply, not a dead pipe."""
    import pickle
    import signal
    import traceback

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the harness's to handle
    requests = os.fdopen(os.dup(0), "rb")
    replies = os.fdopen(os.dup(1), "wb")
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(2, 1)
    sys.stdout = sys.stderr

    def encode(tag, value, detail=""):
        data = json.dumps([tag, value, detail]).encode()
        return struct.pack("<Q", len(data)) + data

    handler = None
    while True:
        header = requests.read(8)
        if len(header) < 8:
            return
        (size,) = struct.unpack("<Q", header)
        request = pickle.loads(requests.read(size))
        try:
            if handler is None:  # "module:factory", named by the harness
                import importlib

                module, _, factory = request.partition(":")
                handler = getattr(importlib.import_module(module), factory)()
                reply = None
            else:
                reply = handler(request)
            data = encode("ok", reply)
        except BaseException as exc:  # noqa: BLE001: a plug-in's SystemExit or KeyboardInterrupt is its failure
            message = " ".join(f"{type(exc).__name__}: {exc}".split())[:500]
            data = encode("error", message, traceback.format_exc()[-4000:])
        try:  # only a failure to reply (its pipe gone) ends the loop: a policy's OSError is its failure
            replies.write(data)
            replies.flush()
        except OSError:
            return
        after = getattr(handler, "after_reply", None)
        if after is not None:  # work the harness need not wait for (a fork server's next child)
            after()
