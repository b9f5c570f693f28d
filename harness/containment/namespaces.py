"""How a process forked from a fork server is contained (`harness.containment.child`):
namespaces of its own inside the sandbox's (user, mount, PID, IPC, network, UTS), every
mount read-only but its own /tmp and /dev/shm, a private writable layer over each compiled
cache, an empty /proc, and no capability left (no new privileges, not dumpable)."""

from __future__ import annotations

import ctypes
import os
import shutil
import signal


CACHE_COPIES: list = []  # in a sandboxed child: (hidden host cache, its private copy) pairs, made at start

_NEWNS, _NEWUTS, _NEWIPC, _NEWUSER, _NEWPID, _NEWNET = 0x20000, 0x4000000, 0x8000000, 0x10000000, 0x20000000, 0x40000000
_MS_RDONLY, _MS_NOSUID, _MS_NODEV, _MS_NOEXEC, _MS_REMOUNT, _MS_BIND = 1, 2, 4, 8, 32, 4096
_MS_REC, _MS_PRIVATE = 0x4000, 0x40000
_SYS_OPEN_TREE, _SYS_MOVE_MOUNT = 428, 429  # the same number on every architecture
_AT_FDCWD, _OPEN_TREE_CLONE, _AT_RECURSIVE, _MOVE_MOUNT_F_EMPTY_PATH = -100, 1, 0x8000, 4
_PR_SET_PDEATHSIG, _PR_SET_DUMPABLE, _PR_CAPBSET_DROP, _PR_SET_NO_NEW_PRIVS = 1, 4, 24, 38


def _libc():
    return ctypes.CDLL(None, use_errno=True)


def _check(result: int, doing: str) -> None:
    if result != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, f"{doing}: {os.strerror(errno)}")


def open_fds() -> list[int]:
    return [int(name) for name in os.listdir("/proc/self/fd")]


def close_all_but(keep: set, fds: list[int] | None = None) -> None:
    for fd in open_fds() if fds is None else fds:
        if fd not in keep:
            try:
                os.close(fd)
            except OSError:  # the listing's own descriptor, closed by now
                pass


SHARED_READ_ONLY = ("/usr/",)  # where a shared mapping may point: files no process of the run writes
_BEFORE_PLUGINS: frozenset | None = None  # the shared mappings this process held before it imported plug-ins


def shared_mappings(maps: str = "/proc/self/maps") -> frozenset:
    """This process's shared memory mappings (address, device, inode, permissions, path), a
    read-only mapping of a system file (the C library's locale cache) left out."""
    found = set()
    with open(maps) as lines:
        for line in lines:
            fields = line.split(maxsplit=5)
            perms, path = fields[1], (fields[5].strip() if len(fields) > 5 else "")
            if perms[3] == "s" and ("w" in perms or not path.startswith(SHARED_READ_ONLY)):
                found.add((fields[0], fields[3], fields[4], perms, path))
    return frozenset(found)


def before_plugins() -> None:
    """Note the shared mappings held now, before this process (a fork server) imports a
    plug-in for the first time: what the harness's own modules made (numba's lock of its
    threads' start)."""
    global _BEFORE_PLUGINS
    if _BEFORE_PLUGINS is None:
        _BEFORE_PLUGINS = shared_mappings()


def refuse_shared_memory() -> None:
    """In a process just forked from a fork server that imported plug-ins: raise where it
    holds a shared mapping the server did not hold before that (one every process forked
    from it would share, which a plug-in's import could make), so that no state passes
    from one episode's process to another's."""
    if _BEFORE_PLUGINS is None:  # no plug-in ran where this process was forked
        return
    made = shared_mappings() - _BEFORE_PLUGINS
    if made:
        _, _, _, perms, path = sorted(made)[0]
        raise RuntimeError(f"it inherited shared memory ({perms} {path or 'anonymous'}) made by a plug-in in its fork "
                           "server: no state may pass from one episode's process to another's")


def own_namespaces() -> None:
    """Unshare everything but the file system's content, map this uid onto itself, then fork
    once more (a new PID namespace holds only the children made after it): the caller goes
    on in the grandchild, PID 1 of its namespace; the middle process waits for it, holding
    nothing, and its death (a kill from the fork server) kills the grandchild."""
    libc = _libc()
    uid, gid = os.getuid(), os.getgid()
    _check(libc.unshare(_NEWUSER | _NEWNS | _NEWPID | _NEWIPC | _NEWNET | _NEWUTS), "unshare")
    for name, text in (("setgroups", "deny"), ("uid_map", f"{uid} {uid} 1"), ("gid_map", f"{gid} {gid} 1")):
        with open(f"/proc/self/{name}", "w") as f:
            f.write(text)
    fds = open_fds()  # listed before the fork: the grandchild soon hides /proc in the mount namespace they share
    pid = os.fork()
    if pid:
        close_all_but(set(), fds)
        code = 0
        try:
            code = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
        except ChildProcessError:
            pass
        os._exit(code if 0 <= code < 256 else 1)  # the grandchild's (a trial fork reads it)
    _check(libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0), "prctl(PDEATHSIG)")


_ST_TO_MS = ((1, 1), (2, 2), (4, 4), (8, 8), (1024, 1024), (2048, 2048), (4096, 1 << 21))  # statvfs -> mount flags


def _mount_points() -> list[str]:
    with open("/proc/self/mountinfo") as f:
        points = [line.split()[4].encode().decode("unicode_escape") for line in f]
    return sorted(set(points), key=len)


def _make_read_only(libc, point: str) -> None:
    """Remount the mount at `point` read-only where it is not, keeping its other flags (a
    locked flag must be kept)."""
    flags = os.statvfs(point).f_flag
    if flags & 1:
        return
    kept = sum(ms for st, ms in _ST_TO_MS if flags & st)
    _check(libc.mount(None, point.encode(), None, _MS_REMOUNT | _MS_BIND | _MS_RDONLY | kept, None),
           f"make {point} read-only")


def _private_mounts(tmpfs: str = "") -> None:
    """Everything the sandbox shares read-only; a private /tmp and /dev/shm (with the
    `tmpfs` size option); private, writable copies of the compiled caches (a kernel the
    fork server did not compile, a plug-in metric's, is compiled and cached there, and
    nothing written there reaches a later episode)."""
    libc = _libc()
    _check(libc.mount(b"none", b"/", None, _MS_REC | _MS_PRIVATE, None), "make / private")
    for point in _mount_points():
        if point == "/proc" or point.startswith("/proc/"):
            continue
        _make_read_only(libc, point)
    points = _mount_points()
    for where in ("/tmp", "/dev/shm"):
        if os.path.isdir(where):
            _fresh_tmpfs(libc, where, [p for p in points if p.startswith(where + "/")], tmpfs)
    _private_caches(libc)


_OVERLAY: list = []  # whether this kernel mounts overlays in a user namespace (learnt on the first try)


def _private_caches(libc) -> None:
    """Each compiled cache a private, writable layer: an overlay on the host's copy where
    the kernel allows one in a user namespace (one mount, whatever the cache holds), else
    a tmpfs holding a copy of it."""
    if CACHE_COPIES and _OVERLAY != [False]:
        layers = "/tmp/.caches"
        os.makedirs(layers, exist_ok=True)
        try:
            for index, (hidden, cache) in enumerate(CACHE_COPIES):
                upper, work = f"{layers}/{index}/upper", f"{layers}/{index}/work"
                os.makedirs(upper)
                os.makedirs(work)
                options = f"lowerdir={hidden},upperdir={upper},workdir={work},userxattr".encode()
                _check(libc.mount(b"overlay", cache.encode(), b"overlay", _MS_NOSUID | _MS_NODEV, options),
                       f"mount an overlay at {cache}")
            _OVERLAY[:] = [True]
            return
        except OSError:
            if _OVERLAY == [True]:
                raise
            _OVERLAY[:] = [False]
            shutil.rmtree(layers, ignore_errors=True)
    for hidden, cache in CACHE_COPIES:
        _check(libc.mount(b"tmpfs", cache.encode(), b"tmpfs", _MS_NOSUID | _MS_NODEV, b"mode=755"), f"mount {cache}")
        for name in os.listdir(hidden):
            shutil.copy2(os.path.join(hidden, name), cache)


def _fresh_tmpfs(libc, where: str, below: list[str], options: str = "") -> None:
    """A new, empty tmpfs at `where` that still shows the (read-only) mounts `below` it, as
    where the project or its interpreter lives under /tmp: each is detached as a copy
    (open_tree), then attached at its place in the new tmpfs (move_mount)."""
    tops = [p for p in sorted(below, key=len) if not any(p.startswith(q + "/") for q in below if q != p)]
    trees = []
    for point in tops:
        fd = libc.syscall(_SYS_OPEN_TREE, _AT_FDCWD, point.encode(), _OPEN_TREE_CLONE | _AT_RECURSIVE | os.O_CLOEXEC)
        if fd < 0:
            _check(-1, f"open_tree {point}")
        trees.append((point, fd, os.path.isdir(point)))
    _check(libc.mount(b"tmpfs", where.encode(), b"tmpfs", _MS_NOSUID | _MS_NODEV, f"mode=1777{options}".encode()),
           f"mount {where}")
    for point, fd, is_dir in trees:
        if is_dir:
            os.makedirs(point, exist_ok=True)
        else:
            os.makedirs(os.path.dirname(point), exist_ok=True)
            open(point, "a").close()
        _check(libc.syscall(_SYS_MOVE_MOUNT, fd, b"", _AT_FDCWD, point.encode(), _MOVE_MOUNT_F_EMPTY_PATH),
               f"move_mount {point}")
        os.close(fd)
        _make_read_only(libc, point)  # a copy that came back writable
    os.chmod(where, 0o1777)


def _hide_proc() -> None:
    libc = _libc()
    _check(libc.mount(b"tmpfs", b"/proc", b"tmpfs", _MS_RDONLY | _MS_NOSUID | _MS_NODEV | _MS_NOEXEC, b"size=4k"),
           "hide /proc")


class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]


def _drop_privileges() -> None:
    """No capability left in any set, none to gain (no new privileges), not dumpable."""
    libc = _libc()
    _check(libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), "prctl(NO_NEW_PRIVS)")
    for cap in range(64):
        if libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0 and ctypes.get_errno() == 22:  # EINVAL: past the last
            break
    header, data = _CapHeader(0x20080522, 0), (_CapData * 2)()
    _check(libc.capset(ctypes.byref(header), data), "capset")
    _check(libc.prctl(_PR_SET_DUMPABLE, 0, 0, 0, 0), "prctl(DUMPABLE)")


def confine(tmpfs: str = "") -> None:
    _private_mounts(tmpfs)
    _hide_proc()
    _drop_privileges()


def contain() -> None:
    """The whole containment of a forked child (the fork server's trial fork): namespaces
    of its own, then the mounts, /proc and capabilities; raises where one cannot be had."""
    own_namespaces()
    confine()
