"""Executors run task functions over argument tuples and yield results as they finish
(`Executor`: the protocol every one follows). They are a registry kind: `local` (a process
pool of workers forked from a fork server; with one worker it runs in-process) and
`dask`; a suite's `executor: {kind: ...}` names one, and a new executor is one module and
one `register("executor", id, "module:Class", description)`."""

from __future__ import annotations

import os
import signal
from pathlib import Path
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from typing import Iterator, Protocol, runtime_checkable

from ..errors import RunAborted
from .shared import SharedFiles
from .workers import default_workers, kernel_threads, pool_context, prepare_pool_worker


def _noop() -> None:
    return None


@runtime_checkable
class Executor(Protocol):
    """What the runner, training and the report ask of an executor. It is built as
    `cls(workers, plugins, address=...)` and used as a context manager (entering starts its
    workers, with the suite's plug-in modules imported in each; leaving stops them, at once
    when an exception ends the block)."""

    workers: int  # how many tasks run at once
    kernel_threads: int | None  # each worker's compiled-kernel threads once entered (None: in-process)
    ships: bool  # whether workers lack the client's folders: tasks then get `send`'s shipments, not paths
    # (optional for a plug-in executor: one without it is taken to share the folders)

    @property
    def pooled(self) -> bool:
        """Whether tasks run in other processes (several workers): training then fits
        several models side by side and untrained policies play while learners train."""

    def run(self, fn, arg_tuples) -> Iterator:
        """Yield `fn(*args)` for each tuple, in completion order (in-process: in order). `fn`
        is a top-level function; it and its arguments must pickle."""

    def share(self, value):
        """What tasks get in place of `value`, a large argument many of them need (each
        worker loads it once), or the value itself in-process."""

    def send(self, path, kind: str):
        """Where `ships`: a `transport.Shipment` of the file or folder `path` ("instances"
        or "models" is its `kind`), which a task's worker turns into a local copy."""

    def __enter__(self) -> "Executor": ...

    def __exit__(self, exc_type, exc, tb) -> None: ...


class LocalExecutor:
    """A process pool on this machine (workers forked from a fork server holding the
    libraries, `workers.pool_context`); with one worker, in-process."""

    ships = False  # the workers share this machine's folders

    def __init__(self, workers: int | None = None, plugins: list[str] | None = None, address: str | None = None,
                 shared_folder: bool | None = None):
        self.workers = workers or default_workers()
        self.plugins = plugins or ()
        self._pool = None
        self._shared = SharedFiles()
        self.kernel_threads = None  # the workers' compiled-kernel threads (None: in-process, this thread's)

    def __enter__(self):
        if self.workers > 1:
            threads = self.kernel_threads = kernel_threads(self.workers)
            self._pool = ProcessPoolExecutor(self.workers, mp_context=pool_context(),
                                             initializer=prepare_pool_worker,
                                             initargs=(self.plugins, threads, os.getpid()))
            self._start_workers()
        else:
            from ..containment.plugin_probe import load_plugins

            load_plugins(self.plugins)
        return self

    def _start_workers(self) -> None:
        """Start every worker now, with Ctrl-C ignored: a child that inherits an ignored
        SIGINT keeps ignoring it from its first instruction, so a Ctrl-C that reaches the
        whole process group while workers are still importing cannot print their
        tracebacks. The main process handles Ctrl-C and stops them."""
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            wait([self._pool.submit(_noop) for _ in range(self.workers)])
        finally:
            signal.signal(signal.SIGINT, previous)

    def __exit__(self, exc_type, exc, tb):
        if self._pool is not None:
            if exc_type is not None:  # interrupted or failed: stop the workers now
                for process in list((self._pool._processes or {}).values()):
                    process.terminate()
            self._pool.shutdown(wait=exc_type is None, cancel_futures=True)
            self._pool = None
        self._shared.close()

    @property
    def pooled(self) -> bool:
        return self.workers > 1

    def share(self, value):
        """What tasks get in place of `value`, a large argument many of them need: on
        workers, a reference each worker process loads once (`shared.SharedFile`); in-process
        the value itself."""
        return value if self._pool is None else self._shared.share(value)

    def send(self, path, kind: str):
        """The path itself: the workers see this machine's folders (`ships` is False)."""
        return str(path)

    def run(self, fn, arg_tuples):
        """Yield `fn(*args)` for each tuple, in completion order (in-process: in order)."""
        if self._pool is None:
            for args in arg_tuples:
                yield fn(*args)
            return
        pending = set()
        queue = iter(arg_tuples)
        limit = self.workers * 4  # bounded look-ahead keeps memory flat for big suites
        # a pool broken by a worker's end says so where a result is read, or, once it is
        # known broken, where the next task is submitted: the same one line either way
        try:
            while True:
                for args in queue:
                    pending.add(self._pool.submit(fn, *args))
                    if len(pending) >= limit:
                        break
                if not pending:
                    return
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    yield future.result()
        except BrokenProcessPool:
            raise RunAborted("a worker process ended abruptly (plug-in code that exits its process, such "
                             "as a policy calling os._exit with isolation: none?); finished episodes are "
                             "stored: run again to resume, with isolation: process to contain it") from None


def make_executor(spec, workers_override: int | None = None, plugins=None) -> Executor:
    """The executor a suite's `executor:` names (a registered id), not yet entered."""
    from .. import registry

    cls = registry.resolve("executor", spec.kind, "executor.kind")
    folder = {"shared_folder": spec.shared_folder} if spec.shared_folder is not None else {}
    return cls(workers_override or spec.workers, plugins, address=spec.address, **folder)


def ships(executor) -> bool:
    """Whether `executor`'s workers lack the client's folders (tasks get shipments)."""
    return executor is not None and getattr(executor, "ships", False) is True


def instance_where(executor, cache_dir, key: str):
    """What a task is given to find instance `key` of the cache `cache_dir`: the folder's
    path, or its shipment where the workers do not see it (a dict of shipments by key, a
    training task's, gives its own)."""
    if isinstance(cache_dir, dict):
        return cache_dir[key]
    return executor.send(Path(cache_dir) / key, "instances") if ships(executor) else str(cache_dir)


def model_where(executor, path):
    """What a task is given for the model file `path` (None: no model)."""
    return executor.send(path, "models") if path is not None and ships(executor) else path


def is_pooled(executor) -> bool:
    """Whether `executor` (or None: in-process) runs tasks on other processes."""
    return executor is not None and executor.pooled
