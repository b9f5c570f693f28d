"""PyBullet access: the module imported quietly (the C extension prints its build time and
argv to stdout on import and connect), DIRECT clients, and a `Scene` loaded into one."""

from __future__ import annotations

import contextlib
import os
import sys

import numpy as np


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


class BulletScene:
    """The scene loaded into its own PyBullet DIRECT client. `body_ids[k]` is the PyBullet
    unique id of `scene.bodies[k]`; `target_ids` those of the targets."""

    def __init__(self, scene: Scene):
        p = pybullet()
        self.scene = scene
        self.client = new_client()
        self.body_ids: list[int] = []
        for body in scene.bodies:
            mesh = body.mesh()
            vertices = np.asarray(mesh.vertices, dtype=float).tolist()
            indices = np.asarray(mesh.faces, dtype=int).reshape(-1).tolist()
            visual = self.client.createVisualShape(
                p.GEOM_MESH, vertices=vertices, indices=indices, rgbaColor=list(body.color)
            )
            collision = self.client.createCollisionShape(p.GEOM_MESH, vertices=vertices, indices=indices)
            self.body_ids.append(self.client.createMultiBody(0, collision, visual))
        self._index_of_uid = np.full(max(self.body_ids, default=-1) + 2, -1, np.int64)
        self._index_of_uid[self.body_ids] = np.arange(len(self.body_ids))

    def body_index(self, uids: np.ndarray) -> np.ndarray:
        """Index into `scene.bodies` of each PyBullet unique id (-1 for none)."""
        uids = np.asarray(uids, np.int64)
        valid = (uids >= 0) & (uids < len(self._index_of_uid))
        return np.where(valid, self._index_of_uid[np.where(valid, uids, 0)], -1)

    def close(self) -> None:
        try:
            self.client.disconnect()
        except Exception:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
