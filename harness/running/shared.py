"""Large task arguments sent to a `local` executor's workers once: a learner's trained
policy, which every roll-in and validation episode of an iteration needs (a forest of 40
trees is megabytes; ForwardTraining's policy at step t holds t of them). Pickled with each
task, it was pickled, piped and unpickled once per task; shared, it is pickled into a file
once, and each worker process loads it at its first task that needs it and keeps it for
the others, which get the same object (as the tasks of an in-process run do)."""

from __future__ import annotations

import itertools
import os
import pickle
import shutil
import tempfile
import weakref
from collections import OrderedDict

# the objects this process loaded, by file: a training shares one policy at a time
_LOADED: "OrderedDict[str, object]" = OrderedDict()
_KEEP = 3


def load_shared(path: str):
    """The object shared in `path`, loaded once per process (what a `SharedFile`
    unpickles to in a worker)."""
    if path in _LOADED:
        _LOADED.move_to_end(path)
        return _LOADED[path]
    with open(path, "rb") as stream:
        value = pickle.load(stream)
    _LOADED[path] = value
    while len(_LOADED) > _KEEP:
        _LOADED.popitem(last=False)
    return value


class SharedFile:
    """A reference to a shared object: pickled, a few bytes; unpickled in a worker, the
    object itself (`load_shared`). Its file is removed once the main process drops it
    (the tasks that carried it have finished by then: an executor's map returns after
    its last result)."""

    def __init__(self, path: str):
        self.path = path
        weakref.finalize(self, _remove, path)

    def __reduce__(self):
        return load_shared, (self.path,)


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


class SharedFiles:
    """An executor's shared objects: files in a directory of its own, removed with it."""

    def __init__(self):
        self._dir: str | None = None
        self._count = itertools.count()

    def share(self, value) -> SharedFile:
        if self._dir is None:
            self._dir = tempfile.mkdtemp(prefix="infogather-shared-")
        path = os.path.join(self._dir, f"{next(self._count)}.pkl")
        with open(path, "wb") as stream:
            pickle.dump(value, stream, protocol=pickle.HIGHEST_PROTOCOL)
        return SharedFile(path)

    def close(self) -> None:
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None
