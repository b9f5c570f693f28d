"""PyBullet access: one DIRECT client per process, imported quietly (the C extension
prints its build time and argv to stdout on import and connect)."""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def _quiet_fds():
    """Silence C-level stdout/stderr writes inside the block."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def pybullet():
    """The `pybullet` module, imported without its banner."""
    if "pybullet" not in sys.modules:
        with _quiet_fds():
            import pybullet  # noqa: F401
    return sys.modules["pybullet"]


def new_client():
    """A fresh `BulletClient` in DIRECT mode (no GUI, TinyRenderer available)."""
    p = pybullet()
    with _quiet_fds():
        from pybullet_utils import bullet_client

        return bullet_client.BulletClient(connection_mode=p.DIRECT)
