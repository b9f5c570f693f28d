"""The Dask executor: `executor: {kind: dask, address: "tcp://host:8786"}` connects to a
running `distributed` scheduler, whose workers must run one thread each (a worker with
more is refused: the compiled kernels are entered from one thread per process); without an address a `LocalCluster` (processes, one
thread each, no fixed dashboard port) is started and shut down with the run. Workers need
nothing but the installed package (and the suite's plug-in modules importable)."""

from __future__ import annotations

import logging

from ..errors import HarnessError
from .workers import default_workers, prepare_worker

try:
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # the dask extra is not installed: DaskExecutor says so when used
    WorkerPlugin = object


class _ImportPlugins(WorkerPlugin):
    """Worker plug-in: every worker (also one restarted after a crash) imports the suite's
    plug-in modules and sets its compiled-kernel thread count."""

    name = "infogather-plugins"

    def __init__(self, plugins, threads):
        self.plugins = plugins
        self.threads = threads

    def setup(self, worker):
        prepare_worker(self.plugins, self.threads)


class DaskExecutor:
    def __init__(self, workers: int | None = None, plugins=None, address: str | None = None,
                 retries: int = 2):
        self.address = address
        self.workers = workers or default_workers()
        self.plugins = plugins or ()
        self.retries = retries
        self.cluster = None
        self.client = None
        self.kernel_threads = None  # the workers' compiled-kernel threads, once started

    @property
    def pooled(self) -> bool:
        return self.workers > 1

    def __enter__(self):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise HarnessError("executor.kind: 'dask' needs the dask extra: pip install -e '.[dask]'") from None
        if self.address:
            try:
                self.client = Client(self.address, timeout=5)
            except (OSError, TimeoutError) as exc:
                raise HarnessError(f"executor.address: cannot reach the Dask scheduler at {self.address!r} "
                                   f"({exc})") from None
            self._one_thread_each()
            threads = 1
        else:
            import dask

            # the workers' statistical profiler samples task threads every 10 ms: it costs
            # a third of the throughput of our short CPU-bound tasks, and we do not read it
            with dask.config.set({"distributed.worker.profile.enabled": False}):
                self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                            dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            threads = max(1, default_workers() // self.workers)
        self.kernel_threads = threads
        self.client.register_plugin(_ImportPlugins(self.plugins, threads))
        return self

    def _one_thread_each(self) -> None:
        """Refuse a cluster whose workers run several task threads: a process calls the
        compiled kernels from one thread at a time (numba's workqueue layer, the one the
        harness uses, is not safe to enter from several threads at once)."""
        crowded = sorted((address, info.get("nthreads", 1))
                         for address, info in self.client.scheduler_info().get("workers", {}).items()
                         if info.get("nthreads", 1) > 1)
        if crowded:
            self.client.close()
            self.client = None
            address, threads = crowded[0]
            raise HarnessError(f"executor.address: Dask worker {address} runs {threads} threads; the compiled "
                               f"kernels run on one thread per process: start each worker with "
                               f"'dask worker {self.address} --nthreads 1' (one per core)")

    def __exit__(self, exc_type, exc, tb):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None

    def share(self, value):
        """What tasks get in place of `value`, a large argument many of them need: a future
        of it scattered to every worker once (a task given the future gets the value)."""
        [future] = self.client.scatter([value], broadcast=True, hash=False)  # a list: one future per item
        return future

    def run(self, fn, arg_tuples):
        """Yield `fn(*args)` per tuple as they finish; a task whose worker dies is retried."""
        from dask.distributed import as_completed

        futures = [self.client.submit(fn, *args, pure=False, retries=self.retries) for args in arg_tuples]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()
