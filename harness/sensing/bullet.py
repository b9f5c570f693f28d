"""PyBullet access: the module imported quietly (the C extension prints its build time and
argv to stdout on import and connect), DIRECT clients, and a `Scene` loaded into one."""

from __future__ import annotations

import atexit
import contextlib
import os
import sys
import threading
import weakref

import numpy as np


def _flush_c_streams() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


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
        _flush_c_streams()  # what C code buffered goes to /dev/null now, not at exit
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


_IDLE: list = []  # this process's DIRECT clients between scenes, each emptied by resetSimulation
_IDLE_LOCK = threading.Lock()
_CLIENTS: weakref.WeakSet = weakref.WeakSet()  # every client this process connected, idle or not


def new_client():
    """A `BulletClient` in DIRECT mode (no GUI, TinyRenderer available) holding no body:
    an idle one of this process (emptied when its scene closed: 0.6 ms instead of the
    19 ms of connecting anew), else a fresh one. Body ids restart from 0 either way."""
    with _IDLE_LOCK:
        if _IDLE:
            return _IDLE.pop()
    p = pybullet()
    with _quiet_fds():
        from pybullet_utils import bullet_client

        client = bullet_client.BulletClient(connection_mode=p.DIRECT)
    _CLIENTS.add(client)
    return client


def release_client(client) -> None:
    """Hand a client back once its scene is done: emptied, it is kept for the next scene
    (at most a few per process); one that cannot be emptied is disconnected."""
    try:
        client.resetSimulation()
    except Exception:
        pass
    else:
        with _IDLE_LOCK:
            if len(_IDLE) < 4:
                _IDLE.append(client)
                return
    _disconnect(client)


def _disconnect(client) -> None:
    """Disconnect `client` and mark it so (`_client = -1`): its `__del__` then does nothing,
    where it would disconnect again, and at the interpreter's teardown fail with a
    printed traceback."""
    if client._client >= 0 and client._pid == os.getpid():
        try:
            client.disconnect()
        except Exception:
            pass
    client._client = -1


@atexit.register
def _disconnect_all() -> None:
    """Disconnect this process's clients at its exit, while `pybullet` is still whole."""
    with _IDLE_LOCK:
        _IDLE.clear()
    for client in list(_CLIENTS):
        _disconnect(client)


MAX_CHUNK_FACES = 40_000  # PyBullet takes at most 131,072 vertices and 524,288 indices per shape


def _chunks(vertices: np.ndarray, faces: np.ndarray):
    """(vertices, indices) lists of at most MAX_CHUNK_FACES triangles each, vertices
    renumbered per chunk (a large mesh becomes several PyBullet bodies)."""
    if len(faces) <= MAX_CHUNK_FACES:
        yield vertices.tolist(), faces.reshape(-1).astype(int).tolist()
        return
    for lo in range(0, len(faces), MAX_CHUNK_FACES):
        part = faces[lo:lo + MAX_CHUNK_FACES]
        used, local = np.unique(part.reshape(-1), return_inverse=True)
        yield vertices[used].tolist(), local.astype(int).tolist()


class BulletScene:
    """The scene loaded into its own PyBullet DIRECT client. `body_ids[k]` is the PyBullet
    unique id of `scene.bodies[k]`; `target_ids` those of the targets."""

    def __init__(self, scene: Scene):
        p = pybullet()
        self.scene = scene
        self.client = new_client()
        self.body_ids: list[int] = []  # one PyBullet body per chunk of a body's triangles
        owner: list[int] = []
        for index, body in enumerate(scene.bodies):
            mesh = body.mesh()
            faces = np.asarray(mesh.faces, np.int64)
            if body.shape == "mesh" and not mesh.is_watertight:
                # TinyRenderer culls back faces; an open mesh (or one with flipped faces) is
                # drawn from both sides, as Open3D's ray caster sees it
                faces = np.concatenate([faces, faces[:, ::-1]])
            for vertices, indices in _chunks(np.asarray(mesh.vertices, float), faces):
                visual = self.client.createVisualShape(
                    p.GEOM_MESH, vertices=vertices, indices=indices, rgbaColor=list(body.color))
                collision = self.client.createCollisionShape(p.GEOM_MESH, vertices=vertices, indices=indices)
                self.body_ids.append(self.client.createMultiBody(0, collision, visual))
                owner.append(index)
        self._index_of_uid = np.full(max(self.body_ids, default=-1) + 2, -1, np.int64)
        self._index_of_uid[self.body_ids] = owner

    def body_index(self, uids: np.ndarray) -> np.ndarray:
        """Index into `scene.bodies` of each PyBullet unique id (-1 for none)."""
        uids = np.asarray(uids, np.int64)
        valid = (uids >= 0) & (uids < len(self._index_of_uid))
        return np.where(valid, self._index_of_uid[np.where(valid, uids, 0)], -1)

    def close(self) -> None:
        client, self.client = self.client, None
        if client is not None:
            release_client(client)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
