"""What every worker process does: import the suite's plug-ins, give the compiled kernels
their share of the cores, leave Ctrl-C to the main process."""

from __future__ import annotations

import multiprocessing
import os

from ..errors import HarnessError

from ..containment.plugin_probe import load_plugins

INTERRUPTED = False  # set by a real Ctrl-C in this process (`note_interrupt`)
_KERNEL_THREADS: int | None = None  # set by prepare_worker; applied in the thread running a task


WORKERS_VARIABLE = "INFOGATHER_WORKERS"  # the worker count of a run that names none
MAX_WORKERS = 1024  # as a suite's executor.workers


def cores() -> int:
    """The cores this process may run on."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def default_workers() -> int:
    """The worker count of a run that names none (neither `--workers` nor the suite's
    `executor.workers`): `INFOGATHER_WORKERS` where it is set (a machine shared with other
    jobs, a test run whose test processes share the cores already), else one per core."""
    value = os.environ.get(WORKERS_VARIABLE, "").strip()
    if not value:
        return cores()
    return checked_workers(int(value) if value.isdigit() else 0, WORKERS_VARIABLE, value)


def checked_workers(count: int, where: str, given) -> int:
    """`count`, or a one-line error naming `where` and what was `given` where it is not
    a worker count (1 to MAX_WORKERS)."""
    if not 1 <= count <= MAX_WORKERS:
        raise HarnessError(f"{where}: must be a whole number from 1 to {MAX_WORKERS} (got {given!r})")
    return count


def kernel_threads(workers: int) -> int | None:
    """The compiled kernels' threads in each of `workers` local worker processes (so that
    workers x threads fits the cores); None for one worker: the run is in-process."""
    return max(1, cores() // workers) if workers > 1 else None


def prepare_worker(plugins: list[str], threads: int | None = None, parent: int | None = None) -> None:
    """Worker initialiser: import the suite's plug-in modules so their ids resolve; give
    the compiled kernels `threads` threads (so workers x threads fits the cores); leave
    Ctrl-C to the main process; with `parent` (the main process's pid), exit once it is
    gone, however it ended (a killed main process cannot stop its workers, whose policy
    sandboxes die with them)."""
    import signal

    global _KERNEL_THREADS
    if parent is not None:
        watch_parent(parent)
    load_plugins(plugins)
    _KERNEL_THREADS = threads
    apply_thread_budget()
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread (a Dask worker thread): nothing to do
        pass


_SERVER_ENVIRONMENT: tuple | None = None  # os.environ as it was when this process's fork server started


def pool_context():
    """The multiprocessing context of a local pool's workers: forked from a fork server
    that has imported `harness.running.preloaded` (the libraries every worker needs; the
    harness and the plug-ins are imported by each worker, as under spawn). A forked worker
    has the server's environment where a spawned one has its parent's, so the server is
    started anew when this process's environment has changed since it started (a test's
    variable, a plug-in folder added to the path); spawn where the platform has no fork
    server or no way to stop one."""
    global _SERVER_ENVIRONMENT
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    if "forkserver" not in multiprocessing.get_all_start_methods() or not hasattr(server, "_stop"):
        return multiprocessing.get_context("spawn")
    environment = tuple(sorted(os.environ.items()))
    if _SERVER_ENVIRONMENT is not None and environment != _SERVER_ENVIRONMENT:
        server._stop()  # waits for the server, which ends once its children have (none run now)
    _SERVER_ENVIRONMENT = environment
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["harness.running.preloaded"])
    return context


def prepare_pool_worker(plugins: list[str], threads: int, parent: int) -> None:
    """Initialiser of a `local` executor's pool workers: `prepare_worker`, and their exit
    without the interpreter's teardown (registered first, so it runs after every other
    exit hook). The exit hooks run when the worker's tasks end, before multiprocessing
    ends the process: a worker forked from a fork server leaves by `os._exit` and would
    skip them (its policy processes' orderly close). A Dask worker is left to exit its own
    way. What the worker itself starts with multiprocessing is spawned, as from a
    spawned worker: with a fork server's start method numba would guard its threading
    layer with a named semaphore, which a terminated worker leaves for the resource
    tracker to report on the run's stderr."""
    import atexit
    from multiprocessing import util

    multiprocessing.set_start_method("spawn", force=True)
    atexit.register(exit_without_teardown)
    util.Finalize(None, atexit._run_exitfuncs, exitpriority=-100)
    prepare_worker(plugins, threads, parent)


def exit_without_teardown(code: int = 0) -> None:
    """End this process once its exit hooks have run (closing its policy processes, say),
    without the interpreter's teardown of every module and object, which takes a worker
    holding numba, PyBullet and matplotlib most of a second: nothing it holds needs it."""
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def watch_parent(parent: int, interval: float = 1.0) -> None:
    """Exit this process (at once, code 1) when process `parent` has ended, whether or not
    it is this one's parent (a worker forked from a fork server is the server's child)."""
    import select
    import threading
    import time

    def alive() -> bool:
        try:
            os.kill(parent, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            pass
        return True

    def watch():
        try:
            handle = os.pidfd_open(parent)  # readable once the process has ended
        except (AttributeError, OSError):  # no pidfd on this system (or already gone): poll
            while alive():
                time.sleep(interval)
        else:
            select.select([handle], [], [])
        os._exit(1)

    threading.Thread(target=watch, name="watch-parent", daemon=True).start()


def apply_thread_budget() -> None:
    """numba's thread count is per calling thread: set it where the task runs (a Dask
    worker runs tasks in a thread of its own)."""
    if _KERNEL_THREADS is not None:
        import numba

        numba.set_num_threads(max(1, min(_KERNEL_THREADS, numba.config.NUMBA_NUM_THREADS)))


def note_interrupt(signum, frame) -> None:
    """The main process's SIGINT handler: remembers that the user pressed Ctrl-C, so a
    KeyboardInterrupt a policy raises in-process is told apart from it (workers ignore
    SIGINT: there, one can only come from a policy)."""
    global INTERRUPTED
    INTERRUPTED = True
    raise KeyboardInterrupt


def check_workers(resolved, executor) -> None:
    """Refuse `isolation: sandbox` on a cluster with a worker where bubblewrap cannot run
    (one line naming it); with `isolation: process` such a worker starts plain processes
    (`tasks.here`) and the manifest says so for it."""
    if resolved.suite.isolation != "sandbox":
        return
    for address, record in sorted((getattr(executor, "worker_records", None) or {}).items()):
        if not record.get("sandbox", True):
            raise HarnessError(f"isolation: sandbox: Dask worker {address} ({record.get('host')}) cannot sandbox a "
                               f"policy: {record.get('why')}; use 'isolation: process' to run without it there")
