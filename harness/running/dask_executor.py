"""The Dask executor: `executor: {kind: dask, address: "tcp://host:8786"}` connects to a
running `distributed` scheduler, whose workers must run one thread each (a worker with
more is refused: the compiled kernels are entered from one thread per process); without an address a `LocalCluster` (processes, one
thread each, no fixed dashboard port) is started and shut down with the run. Workers need
nothing but the installed package (and the suite's plug-in modules importable).

With an address, workers are not assumed to see the client's results folder: the instances
and models they need reach them through the cluster (`transport`: sent once, kept in each
worker's own folder under its `--local-directory`, checked by content hash), and what they
render or train comes back the same way; `shared_folder: true` (every worker sees the
folders, say over NFS) passes paths instead. A local cluster shares this machine's folders."""

from __future__ import annotations

import logging
from pathlib import Path

from ..errors import HarnessError
from .transport import Shipment, delivered, pack, received, set_worker_root, shipments_in
from .workers import cores, default_workers, prepare_worker

try:
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # the dask extra is not installed: DaskExecutor says so when used
    WorkerPlugin = object


class _ImportPlugins(WorkerPlugin):
    """Worker plug-in: every worker (also one restarted after a crash) imports the suite's
    plug-in modules, sets its compiled-kernel thread count and its own folder for what it
    receives."""

    name = "infogather-plugins"

    def __init__(self, plugins, threads):
        self.plugins = plugins
        self.threads = threads

    def setup(self, worker):
        set_worker_root(Path(worker.local_directory) / "infogather")
        prepare_worker(self.plugins, self.threads)


def _held(value):
    """A task's argument as its result: how sent bytes live on the cluster."""
    return value


def worker_record() -> dict:
    """What a worker reports of itself for the manifest: its host, whether bubblewrap can
    sandbox a policy there (and why not)."""
    import socket

    from ..containment.bwrap import bwrap_status

    usable, why = bwrap_status()
    return {"host": socket.gethostname(), "sandbox": usable, **({"why": why} if not usable else {})}


class DaskExecutor:
    def __init__(self, workers: int | None = None, plugins=None, address: str | None = None,
                 retries: int = 2, shared_folder: bool | None = None):
        self.address = address
        self.workers = workers or default_workers()
        self.plugins = plugins or ()
        self.retries = retries
        self.cluster = None
        self.client = None
        self.kernel_threads = None  # the workers' compiled-kernel threads, once started
        self.ships = not (shared_folder if shared_folder is not None else address is None)
        self.sent: dict = {}  # what was sent to the workers: path -> Shipment
        self.futures: dict = {}  # the futures of what was sent, by key
        self.worker_records: dict = {}  # worker address -> worker_record()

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
            threads = max(1, cores() // self.workers)
        self.kernel_threads = threads
        self.client.register_plugin(_ImportPlugins(self.plugins, threads))
        self.worker_records = dict(sorted(self.client.run(worker_record).items()))
        if self.address:
            self.workers = max(1, len(self.worker_records))
        return self

    def send(self, path, kind: str):
        """A `transport.Shipment` of the client's file or folder `path` (an instance folder,
        a model file). Its bytes are the argument of a task that returns them, so that the
        scheduler can make them again on another worker when the one holding them is lost
        (scattered data would be lost with it); a worker running a task that needs them
        fetches them from a peer once and keeps them in its own folder."""
        key = str(path)  # the client's folders do not change under a run: hashed once each
        if key not in self.sent:
            import warnings

            if not Path(path).exists():
                raise HarnessError(f"{path}: missing, cannot be sent to the Dask workers")
            packed = pack(Path(path))
            with warnings.catch_warnings():  # the bytes are meant to be in the task: see above
                warnings.simplefilter("ignore", UserWarning)
                future = self.client.submit(_held, packed, pure=False)
            self.futures[future.key] = future  # held until the executor closes
            self.sent[key] = Shipment(packed.name, packed.digest, kind, future.key)
        return self.sent[key]

    def received(self) -> dict:
        """{worker address: {"bytes", "entries"}}: what each worker took from the cluster
        for a task (not from its own folder) so far."""
        return dict(sorted(self.client.run(received).items()))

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
        self.sent, self.futures = {}, {}

    def share(self, value):
        """What tasks get in place of `value`, a large argument many of them need: a future
        of it scattered to every worker once (a task given the future gets the value)."""
        [future] = self.client.scatter([value], broadcast=True, hash=False)  # a list: one future per item
        return future

    def _submit(self, fn, args):
        """Submit `fn(*args)`; where its arguments carry shipments, with their payloads as
        dependencies (Dask brings them to the worker that runs it)."""
        shipped = {s.payload for s in shipments_in(args)} if self.sent else ()
        if not shipped:
            return self.client.submit(fn, *args, pure=False, retries=self.retries)
        return self.client.submit(delivered, fn, args, {key: self.futures[key] for key in shipped}, pure=False,
                                  retries=self.retries)

    def run(self, fn, arg_tuples):
        """Yield `fn(*args)` per tuple as they finish; a task whose worker dies is retried."""
        from dask.distributed import as_completed

        futures = [self._submit(fn, args) for args in arg_tuples]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()

