"""Instances and models sent to workers that do not see the results folder (a Dask
cluster without a shared filesystem, `executor: {shared_folder: false}`).

The client's results folder stays the only store: no worker writes to it. What a worker
needs and lacks (a rendered instance, a trained model) is packed on the client, sent
through the cluster (`Shipment`: its name, the SHA-256 of its content and the Dask key of
the bytes, which the scheduler holds as a task's argument) once per worker and written into the worker's own folder, where it is checked
against that hash every time a task takes it from there: an entry altered on disk is
fetched again, never used. What a worker makes (a rendered instance, a fitted model) is
written in its own folder and returned packed; the client checks the hash and writes it
into the store."""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import HarnessError
from ..files import atomic_path

_ROOT: Path | None = None  # this worker's own folder (set by the executor's worker plug-in)


class TransferError(HarnessError):
    """What arrived is not what was sent (its content hash differs)."""


def set_worker_root(path) -> None:
    global _ROOT
    _ROOT = Path(path)


def worker_root() -> Path:
    """This worker's own folder for what reaches it: set by the Dask worker plug-in (under
    the worker's `--local-directory`), else one under the system's temporary folder."""
    global _ROOT
    if _ROOT is None:
        _ROOT = Path(tempfile.gettempdir()) / f"infogather-worker-{os.getuid()}"
    return _ROOT


@dataclass(frozen=True)
class Packed:
    """A file or a folder of files as bytes: `files` maps a path relative to the folder
    (a file's own name for a file) to its content; `digest` is their SHA-256."""

    name: str
    folder: bool
    files: dict = field(repr=False)
    digest: str

    @property
    def size(self) -> int:
        return sum(len(data) for data in self.files.values())


def _entries(path: Path, folder: bool) -> dict:
    if not folder:
        return {path.name: path.read_bytes()}
    return {p.relative_to(path).as_posix(): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def content_digest(files: dict) -> str:
    """SHA-256 of the names and contents of `files`, in name order."""
    h = hashlib.sha256()
    for name in sorted(files):
        data = files[name]
        h.update(f"{name}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


def digest_of(path: Path) -> str | None:
    """The content hash of a file or folder on disk; None when it is absent or unreadable."""
    path = Path(path)
    try:
        return content_digest(_entries(path, path.is_dir())) if path.exists() else None
    except OSError:
        return None


def pack(path: Path) -> Packed:
    path = Path(path)
    folder = path.is_dir()
    files = _entries(path, folder)
    return Packed(path.name, folder, files, content_digest(files))


def unpack(packed: Packed, parent: Path) -> Path:
    """Write `packed` as `parent/<name>` (atomically, replacing what is there) after checking
    its content against its hash; returns that path."""
    if content_digest(packed.files) != packed.digest:
        raise TransferError(f"{packed.name}: content does not match its hash {packed.digest[:12]} (a damaged transfer)")
    target = Path(parent) / packed.name
    with atomic_path(target, directory=packed.folder, replace=True) as tmp:
        if not packed.folder:
            tmp.write_bytes(packed.files[packed.name])
        else:
            for name, data in packed.files.items():
                (tmp / name).parent.mkdir(parents=True, exist_ok=True)
                (tmp / name).write_bytes(data)
    return target


@dataclass(frozen=True)
class Shipment:
    """A file or folder of the client's, as a task carries it to a worker: its name, its
    content hash, the kind of entry (the worker's subfolder: "instances" or "models") and
    the cluster's key of its `Packed` bytes (a task's result, fetched from a peer by each
    worker that runs a task needing them). The client holds the future that keeps them."""

    name: str
    digest: str
    kind: str
    payload: str  # the Dask key of the `Packed` bytes

    def local(self) -> Path:
        """The entry in this worker's own folder: the one there if its content hash is
        right, else fetched (and checked) and written there."""
        parent = worker_root() / self.kind
        target = parent / self.name
        if digest_of(target) == self.digest:
            return target
        packed = _fetch(self.payload)
        if packed.digest != self.digest:
            raise TransferError(f"{self.name}: received {packed.digest[:12]}, expected {self.digest[:12]}")
        return unpack(packed, parent)


_ARRIVED: dict = {}  # the payloads delivered with this worker's current task, by key
RECEIVED = {"bytes": 0, "entries": 0}  # what this worker took from the cluster (not its own folder)


def _fetch(key: str):
    packed = _ARRIVED.get(key)
    if packed is None:
        raise TransferError(f"{key}: not delivered with this task")
    RECEIVED["bytes"] += packed.size
    RECEIVED["entries"] += 1
    return packed


def shipments_in(args) -> list:
    """The `Shipment`s anywhere in `args` (in a handle, a dict, a tuple): what a task's
    worker may need delivered."""
    import io
    import pickle

    found = []

    class Finder(pickle.Pickler):
        def persistent_id(self, obj):
            if isinstance(obj, Shipment):
                found.append(obj)
            return None

    Finder(io.BytesIO(), protocol=pickle.HIGHEST_PROTOCOL).dump(args)
    return found


def delivered(fn, args: tuple, payloads: dict):
    """Run `fn(*args)` on a worker with `payloads` (Dask has fetched them to it: key ->
    `Packed`) at hand for the task's shipments."""
    _ARRIVED.clear()
    _ARRIVED.update(payloads)
    try:
        return fn(*args)
    finally:
        _ARRIVED.clear()


def received() -> dict:
    return dict(RECEIVED)


def instance_folder(where, key: str) -> Path:
    """The cache folder holding instance `key` for a task given `where`: the client's cache
    folder (a path: every worker sees it), a `Shipment` of that instance, or a dict of
    shipments by key (a training's train worlds)."""
    if isinstance(where, dict):
        where = where[key]
    if isinstance(where, Shipment):
        return where.local().parent
    return Path(where)


def model_file(where) -> str | None:
    """A model's path on this worker: `where` itself (a path every worker sees, or None) or
    its `Shipment`'s local copy."""
    return str(where.local()) if isinstance(where, Shipment) else where
