import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SLOW_WEIGHT = 60  # a slow test (a whole run end to end) counts as this many quick ones


def pytest_sessionstart(session):
    """Where a kernel variant the tests use is not cached (the set-up warms the pool
    workers' serial builds; a test in one process uses the parallel ones), compile both
    once here, before the test processes start: each would otherwise compile them on its
    first run, at the same time as the others."""
    if hasattr(session.config, "workerinput"):  # a pytest-xdist worker: its controller did it
        return
    from harness.warmup import cold, every_budget

    if cold(every_budget()):
        subprocess.run([sys.executable, "-m", "harness.warmup", "--all"], cwd=ROOT, check=True)


MACHINE_CORES = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []  # before any pinning


def pytest_configure(config):
    """A pytest-xdist test process runs on cores of its own, its share of the machine's
    (one each where there are as many processes as cores), and so does every process it
    starts. Its own compiled kernels take one thread per core of that share (one: the
    serial variants), since two threads on one core only take turns, and so do the runs it
    starts (`run_cli`) and their policy processes; numba's pool keeps the machine's cores,
    for the tests of the parallel kernels, which ask for them. Without the pinning the test
    processes' runs contend for both cores (docs/performance.md has the test runs with and
    without it). A run a test starts without naming its workers runs in its test process
    (`INFOGATHER_WORKERS=1`): a pool would add its start to every run. Tests of pooled runs
    name their workers; the runs a user starts from the README (`run_cli(..., as_user=True)`)
    take the default on every core."""
    workerinput = getattr(config, "workerinput", None)
    if not workerinput:
        return
    from harness.running.workers import WORKERS_VARIABLE

    os.environ.setdefault(WORKERS_VARIABLE, "1")
    count, index = int(workerinput["workercount"]), int(workerinput["workerid"].removeprefix("gw"))
    if MACHINE_CORES and count > 1 and index < count <= len(MACHINE_CORES):
        share = MACHINE_CORES[index * len(MACHINE_CORES) // count:(index + 1) * len(MACHINE_CORES) // count]
        try:
            os.sched_setaffinity(0, share)
        except OSError:  # a container that forbids it: the processes share the cores, as without xdist
            return
        os.environ.setdefault("NUMBA_NUM_THREADS", str(len(MACHINE_CORES)))  # numba's pool, read once at its import
        import numba

        numba.set_num_threads(min(len(share), numba.config.NUMBA_NUM_THREADS))


def on_every_core() -> None:
    """A subprocess's `preexec_fn`: the machine's cores, not its test process's share."""
    if MACHINE_CORES:
        try:
            os.sched_setaffinity(0, MACHINE_CORES)
        except OSError:
            pass


def pytest_collection_modifyitems(config, items):
    """The test files heaviest first (a `slow` test weighs `SLOW_WEIGHT`, any other 1),
    each file's tests in their own order: pytest-xdist hands out whole files in this order
    (`--no-loadscope-reorder`), so the last file started is a light one and no core waits
    alone on a long end-to-end test at the end of the run."""
    weight: dict = {}
    for item in items:
        weight[item.path] = weight.get(item.path, 0) + (SLOW_WEIGHT if item.get_closest_marker("slow") else 1)
    position = {item.nodeid: index for index, item in enumerate(items)}
    items.sort(key=lambda item: (-weight[item.path], str(item.path), position[item.nodeid]))


def bunny_path() -> str:
    import pybullet_data

    return str(Path(pybullet_data.getDataPath()) / "bunny.obj")


def exported_desk(folder: Path, poses: int = 40, seed: int = 3, noise: str = "none", world: str = "office_desk") -> Path:
    """A desk rendered along its dome as a TUM sequence (export-tum), in `folder`."""
    from harness.spec.config import DatasetSpec
    from harness.sensing.export import export_tum
    from harness.spec.suite import resolve_dataset

    dataset = resolve_dataset(DatasetSpec(name="export", world=world, test=1), None)
    return export_tum(dataset, seed, poses, Path(folder), noise=noise)


@pytest.fixture(scope="session")
def recorded_desk(tmp_path_factory) -> Path:
    """One exported desk sequence (40 frames, office_desk seed 3) shared by the tests."""
    return exported_desk(tmp_path_factory.mktemp("tum") / "desk")


def world_params(world: str, recorded: Path | None = None) -> dict:
    """The parameters a built-in world needs to run in a test (a mesh_file needs a file, a
    recorded world a sequence)."""
    if world == "mesh_file":
        return {"path": bunny_path()}
    if world == "tum_rgbd":
        return {"path": str(recorded), "poses": 30}
    return {}

TINY_SUITE = """
name: tiny
seed: 3
problem: {kind: hidden_unc, T: 4}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 20, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
    sensor: {kind: planar_laser, n_rays: 61}
    train: 1
    test: 3
  - name: desk
    world: office_desk
    pose_graph: {kind: dome, n: 10, radius: 1.3}
    sensor: {kind: depth_camera, width: 40, height: 30}
    problem: {kind: hidden_con, T: 3, budget: 3.0}
    test: 2
policies:
  - id: random
  - id: oracle_greedy
"""


@pytest.fixture
def write_suite(tmp_path):
    def write(text: str, name: str = "suite.yaml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text))
        return path

    return write


@pytest.fixture
def tiny_suite(write_suite):
    return write_suite(TINY_SUITE)


def dataset_2d(world: str, n: int, half: float = 4.5, n_rays: int | None = None):
    """A resolved 2D dataset: `n` uniform nodes with random headings in [-half, half]^2."""
    from harness.spec.config import DatasetSpec, PoseGraphSpec
    from harness.spec.suite import resolve_dataset

    sensor = {"kind": "planar_laser", "n_rays": n_rays} if n_rays else None
    return resolve_dataset(DatasetSpec(name="x", world=world, dimension=2, test=1, sensor=sensor,
                                       pose_graph=PoseGraphSpec(kind="uniform", n=n, look="random",
                                                                lo=(-half, -half, 0.5), hi=(half, half, 0.5))),
                           None)


def instance_2d(world: str, n: int, seed: int, half: float = 4.5, n_rays: int | None = None):
    """A rendered tiny 2D instance (see `dataset_2d`)."""
    from harness.sensing.instance import render_instance

    return render_instance(dataset_2d(world, n, half, n_rays), seed)


def user_env(**values) -> dict:
    """This process's environment with `values`, without the test run's default worker
    count (`pytest_configure`): a subprocess's, started as a user starts it (give it
    `preexec_fn=on_every_core` too)."""
    from harness.running.workers import WORKERS_VARIABLE

    env = dict(os.environ, **values)
    env.pop(WORKERS_VARIABLE, None)
    return env


def run_cli(*args, cwd=None, timeout=600, as_user=False):
    """Run `python -m harness ...` in a subprocess; returns CompletedProcess. It runs on the
    test process's cores with its kernel threads (`pytest_configure`); `as_user`: on every
    core and without the test run's default worker count, as a user runs it."""
    import numba

    env = user_env(PYTHONPATH=str(ROOT)) if as_user else dict(os.environ, PYTHONPATH=str(ROOT),
                                                              NUMBA_NUM_THREADS=str(numba.get_num_threads()))
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], capture_output=True, text=True,
                          errors="replace", cwd=cwd or ROOT, env=env, timeout=timeout,
                          preexec_fn=on_every_core if as_user else None)
