"""A Dask cluster on loopback for the benchmarks and tests: a `dask scheduler` and `n`
`dask worker` processes (one thread each, no nanny, so that a killed worker stays dead),
each worker optionally in a mount namespace (bubblewrap) where a folder is an empty tmpfs
(the client's results folder: a cluster without a shared filesystem)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A scheduler and `n` workers (no nanny: a killed worker stays dead); each worker sees
    `hidden` (unless None) as an empty tmpfs and keeps its own folder under `root/w<i>`."""

    def __init__(self, root: Path, hidden: Path | None, n: int = 2):
        self.address = f"tcp://127.0.0.1:{_free_port()}"
        self.root = root
        log = open(root / "scheduler.log", "w")
        self.scheduler = subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port",
                                           self.address.rsplit(":", 1)[1], "--no-dashboard"],
                                          stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        self.workers = []
        for i in range(n):
            (root / f"w{i}").mkdir()
            log = open(root / f"w{i}.log", "w")
            self.workers.append(subprocess.Popen(
                [*(["bwrap", "--dev-bind", "/", "/", "--tmpfs", str(hidden), "--die-with-parent"] if hidden else []),
                 str(DASK), "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                 "--local-directory", str(root / f"w{i}"), "--name", f"w{i}"],
                stdout=log, stderr=subprocess.STDOUT, start_new_session=True, cwd=ROOT))
        self._wait_for(n)

    def _wait_for(self, n: int) -> None:
        from dask.distributed import Client

        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                with Client(self.address, timeout=5) as client:
                    client.wait_for_workers(n, timeout=max(1, deadline - time.monotonic()))
                    return
            except (OSError, TimeoutError):
                time.sleep(0.5)
        raise RuntimeError("the cluster did not start: " + (self.root / "w0.log").read_text()[-2000:])

    def kill_worker(self, i: int) -> None:
        os.killpg(self.workers[i].pid, signal.SIGKILL)

    def close(self) -> None:
        for process in [*self.workers, self.scheduler]:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
            process.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
