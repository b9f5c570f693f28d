"""Resource limits of a contained child (docs/isolation.md): its address space
(RLIMIT_AS), the size of its private /tmp and /dev/shm (a sandbox's tmpfs), and the tasks
(processes and threads) it may run at once: a pids cgroup where this process can make one
(as root), else RLIMIT_NPROC where that counts only the child's user (not as root)."""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass
from pathlib import Path

PIDS_HIERARCHIES = ("/sys/fs/cgroup/pids", "/sys/fs/cgroup/unified", "/sys/fs/cgroup")
_NAMES = itertools.count()


@dataclass(frozen=True)
class ResourceLimits:
    """A child's limits; None: not limited."""

    memory_bytes: int | None = None
    tmp_bytes: int | None = None
    tasks: int | None = None

    @classmethod
    def from_spec(cls, spec) -> "ResourceLimits":
        """From a suite's `limits:` (`config.LimitsSpec`)."""
        return cls(int(spec.memory_gib * 2**30), int(spec.tmp_mib * 2**20), int(spec.tasks))


def apply_in_child(limits: ResourceLimits | None, in_cgroup: bool = False) -> None:
    """In the child itself, before any plug-in code runs: the address space, and the task
    count where no cgroup holds it (`in_cgroup`) and RLIMIT_NPROC counts only this user's
    processes (not root's)."""
    import resource

    if limits is None:
        return
    if limits.memory_bytes is not None:
        resource.setrlimit(resource.RLIMIT_AS, (limits.memory_bytes, limits.memory_bytes))
    if limits.tasks is not None and not in_cgroup and os.getuid() != 0:
        resource.setrlimit(resource.RLIMIT_NPROC, (limits.tasks, limits.tasks))


def tmpfs_options(limits: ResourceLimits | None) -> str:
    """The mount options that bound a private tmpfs."""
    return f",size={limits.tmp_bytes}" if limits is not None and limits.tmp_bytes else ""


def pids_cgroup(tasks: int | None) -> Path | None:
    """A new pids cgroup allowing `tasks` tasks, or None where none can be made here."""
    if tasks is None or os.geteuid() != 0:
        return None
    for root in PIDS_HIERARCHIES:
        if not os.path.exists(os.path.join(root, "pids.max")) and not os.path.exists(
                os.path.join(root, "cgroup.procs")):
            continue
        folder = Path(root) / f"infogather-{os.getpid()}-{next(_NAMES)}"
        try:
            folder.mkdir()
        except OSError:
            continue
        try:
            (folder / "pids.max").write_text(str(tasks))
            return folder
        except OSError:
            remove_cgroup(folder)
    return None


def enter_cgroup_command(folder: Path, command: list[str]) -> list[str]:
    """`command`, started inside the cgroup `folder` (its first process enters it before
    it execs, so every process it starts is counted)."""
    return ["/bin/sh", "-c", f'echo $$ > "{folder}/cgroup.procs" && exec "$@"', "sh", *command]


def remove_cgroup(folder: Path | None, tries: int = 20) -> None:
    """Remove a cgroup once its processes are gone (they end with the child's first
    process; waited for briefly, then left for the system)."""
    import time

    for _ in range(tries if folder is not None else 0):
        try:
            os.rmdir(folder)
            return
        except FileNotFoundError:
            return
        except OSError:
            time.sleep(0.02)


def limits_record(limits: ResourceLimits | None) -> dict:
    """What the manifest says of the limits: each one, and how the task count is held."""
    if limits is None:
        return {}
    probe = pids_cgroup(limits.tasks)
    remove_cgroup(probe)
    held = "a pids cgroup" if probe is not None else ("RLIMIT_NPROC" if os.geteuid() != 0 else "not limited here")
    return {"memory_bytes": limits.memory_bytes, "tmp_bytes": limits.tmp_bytes, "tasks": limits.tasks,
            "tasks_held_by": held}
