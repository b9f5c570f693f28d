"""The bubblewrap sandbox's command line: whether bwrap runs here, its namespaces, and what
a contained child sees (`harness.containment.sandbox` starts and talks to the child). Where the harness
runs as root, bwrap makes the namespaces with root's privileges and no user namespace (one
would map the sandbox's user onto host root), and the child becomes `nobody` before it runs
anything (setpriv, every capability dropped)."""

from __future__ import annotations

import functools
import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

from ..errors import HarnessError
from ..registry import BUILT_IN_PACKAGES, module_location

# what a policy process may import of ours (`worlds`: a prior's generators; never a test seed)
POLICY_PACKAGES = BUILT_IN_PACKAGES


@functools.lru_cache(maxsize=1)
def bwrap_status() -> tuple[bool, str]:
    """(usable, why not): whether bubblewrap can start a contained process here."""
    path = shutil.which("bwrap")
    if path is None:
        return False, "bubblewrap (bwrap) is not installed (Debian: apt-get install bubblewrap)"
    try:
        done = subprocess.run([path, *_namespace_args(), "--ro-bind", "/", "/", "true"], capture_output=True,
                              text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"bwrap cannot run ({exc})"
    if done.returncode != 0:
        return False, f"bwrap cannot create namespaces here ({done.stderr.strip()[:200] or done.returncode})"
    return True, ""


def check_sandbox(required: bool) -> str | None:
    """None when the sandbox can run; else the one-line reason (an error if `required`)."""
    usable, why = bwrap_status()
    if usable:
        return None
    if required:
        raise HarnessError(f"isolation: sandbox: {why}; use 'isolation: process' to run without it")
    return why


def _namespace_args() -> list[str]:
    if os.geteuid() == 0:  # setpriv (in the child) needs to change its user, then drops every capability
        return ["--unshare-pid", "--unshare-ipc", "--unshare-net", "--unshare-uts", "--unshare-cgroup-try",
                "--cap-drop", "ALL", *(a for cap in ("SETUID", "SETGID", "SETPCAP") for a in ("--cap-add", f"CAP_{cap}")),
                "--die-with-parent", "--new-session"]
    return ["--unshare-all", "--uid", str(NOBODY), "--gid", str(NOBODY), "--cap-drop", "ALL", "--die-with-parent",
            "--new-session"]


def plugin_files(modules, folders) -> list[Path]:
    """The file or package folder of each plug-in module (`registry.module_location`): what
    a contained child is shown of them. Installed packages are visible there already."""
    installed = {Path(p).resolve() for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}
    found = []
    for name in modules:
        path = module_location(name.split(".")[0], folders)
        if path is None or any(parent in installed for parent in path.resolve().parents):
            continue
        if path not in found:
            found.append(path)
    return found


def package_roots() -> list[str]:
    """The folders this process imports the harness's packages from (a checkout, or the
    installed location): a contained child puts them first on its path, so that it runs
    the same code as the process that started it, never another installed copy."""
    roots = []
    for name in POLICY_PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.origin:
            roots.append(str(Path(spec.origin).parent.parent))
    return list(dict.fromkeys(roots))


def _bwrap_args(plugins: list[Path], files: list[Path], writable=(), tmp_bytes: int | None = None):
    """bwrap's arguments, and the (source, destination) copies the child makes at start:
    each package's compiled caches (Python's and numba's) are copied into a private tmpfs
    at their own path, so the child loads them without being able to write the host's."""
    size = ["--size", str(tmp_bytes)] if tmp_bytes else []
    args = [shutil.which("bwrap"), *_namespace_args(), "--proc", "/proc", "--dev", "/dev",
            *size, "--perms", "1777", "--tmpfs", "/tmp", *size, "--perms", "1777", "--tmpfs", "/dev/shm"]
    for system in ("/usr", "/lib", "/lib32", "/lib64", "/bin", "/sbin", "/etc"):
        if os.path.islink(system):
            args += ["--symlink", os.readlink(system), system]
        elif os.path.isdir(system):
            args += ["--ro-bind", system, system]
    for prefix in dict.fromkeys([sys.base_prefix, sys.prefix, sys.exec_prefix]):
        if not prefix.startswith("/usr/"):
            args += ["--ro-bind", prefix, prefix]
    copies = []
    for name in POLICY_PACKAGES:
        spec = importlib.util.find_spec(name)  # installed, editable installs included (not only sys.path)
        folder = Path(spec.origin).parent if spec is not None and spec.origin else None
        if folder is None:
            continue
        args += ["--ro-bind", str(folder), str(folder)]
        for index, cache in enumerate(sorted(folder.rglob("__pycache__"))):
            hidden = f"/.host-caches/{name}/{index}"
            args += ["--ro-bind", str(cache), hidden, "--perms", "0777", "--tmpfs", str(cache)]
            copies.append((hidden, str(cache)))
    for path in plugins:
        args += ["--ro-bind", str(path), f"/plugins/{path.name}"]
    for path in files:
        args += ["--ro-bind", str(path), str(path)]
    for path in writable:
        args += ["--bind", str(path), str(path)]
    return _open_parents(args) + ["--chdir", "/tmp", "--clearenv"], copies


def _open_parents(args: list[str]) -> list[str]:
    """`args` with each bind's missing parent folders made first, open to all (bwrap makes
    them 0700 for root, whom the sandbox's process is not)."""
    out, made, bound, index = [], {"/"}, [], 0
    while index < len(args):
        if args[index] in ("--ro-bind", "--bind"):
            dest = args[index + 2]
            for parent in map(str, reversed(Path(dest).parents)):
                inside = any(parent == b or parent.startswith(b.rstrip("/") + "/") for b in bound)
                if parent not in made and not inside:
                    out += ["--perms", "0755", "--dir", parent]
                made.add(parent)
            bound.append(dest)
            out += args[index:index + 3]
            index += 3
        else:
            out.append(args[index])
            index += 1
    return out


NOBODY = 65534  # the host user a sandbox's process runs as
# as root, bwrap makes the namespaces with root's own privileges (no user namespace: it would
# map the sandbox's user onto host root), and the child becomes NOBODY before it runs
_AS_NOBODY = ["/usr/bin/setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups", "--inh-caps=-all",
              "--bounding-set=-all", "--no-new-privs", "--"]
