"""Executors run task functions over argument tuples and yield results as they finish.
`local` is a process pool (spawned workers); with one worker it runs in-process."""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from ..errors import RunAborted
from .shared import SharedFiles
from .workers import default_workers, kernel_threads, prepare_pool_worker


def _noop() -> None:
    return None


class LocalExecutor:
    def __init__(self, workers: int | None = None, plugins: list[str] | None = None):
        self.workers = workers or default_workers()
        self.plugins = plugins or ()
        self._pool = None
        self._shared = SharedFiles()
        self.kernel_threads = None  # the workers' compiled-kernel threads (None: in-process, this thread's)

    def __enter__(self):
        if self.workers > 1:
            threads = self.kernel_threads = kernel_threads(self.workers)
            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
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

    def share(self, value):
        """What tasks get in place of `value`, a large argument many of them need: on
        workers, a reference each worker process loads once (`shared.SharedFile`); in-process
        the value itself."""
        return value if self._pool is None else self._shared.share(value)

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


def make_executor(spec, workers_override: int | None = None, plugins=None):
    if spec.kind == "local":
        return LocalExecutor(workers_override or spec.workers, plugins)
    from .dask_executor import DaskExecutor  # optional extra

    return DaskExecutor(spec.address, workers_override or spec.workers, plugins)
