"""Compile every compiled kernel a run uses, once per machine, into numba's on-disk cache
(beside the sources): the surface voxelisation, the belief update and the information-gain
kernels, for 3D and 2D grids, by rendering two tiny worlds and running a belief on them,
and the kernels of the learners' trained policies.
`scripts/setup.sh` runs it as its last step, so a newcomer's first run loads the kernels
instead of compiling them; a run that finds them uncached (`cold`: a set-up without its
last step, a changed kernel's source) runs it first, once, so that its workers, and their
sandboxed policy processes, which cannot write the cache, do not each compile them.

Numba compiles in one thread, so the information-gain kernels and the learners' are
compiled by a second process (`--part ig`: a belief on the tiny worlds' sensor geometry,
no rendering) while this one renders the worlds and compiles the rest (the surface
voxelisation, then the belief update's); the episodes that close the warm-up then load
what the other compiled.

The kernels with a parallel loop come in a serial and a parallel variant
(`harness.compiled`): a run warms the one of its workers' kernel budget; the set-up the
one of a run with the default workers (one per core: the serial one), `--all` both.

    python -m harness.warmup [--all]
"""

from __future__ import annotations

import os
import subprocess
import sys
import time


def _tiny():
    from .spec.config import DatasetSpec, PoseGraphSpec

    return [
        # the default 160x120 camera: scans that large are cached (packed marks) when replayed
        DatasetSpec(name="warm_3d", world="office_desk", test=1, pose_graph=PoseGraphSpec(kind="dome", n=6, radius=1.3)),
        DatasetSpec(name="warm_2d", world="parallel_lines", dimension=2, test=1, sensor={"kind": "planar_laser", "n_rays": 61},
                    pose_graph=PoseGraphSpec(kind="uniform", n=6, look="random", lo=(-4, -4, 0.5), hi=(4, 4, 0.5))),
    ]


def warm_ig() -> None:
    """The information-gain kernels, on a prior belief over each tiny world's sensor
    geometry (the scene's grid, pose graph and sensor; nothing is rendered)."""
    import numpy as np

    from .belief import belief_factory
    from .belief.occupancy import scan_ends
    from .running.isolation import SensorGeometry
    from .sensing.instance import make_pose_graph, make_scene, make_sensor
    from .sensing.voxels import Grid
    from .spec.suite import resolve_dataset

    for spec in _tiny():
        dataset = resolve_dataset(spec, None)
        scene = make_scene(dataset, 0)
        graph = make_pose_graph(dataset.pose_graph, scene, 0)
        sensor = make_sensor(dataset.sensor)
        geometry = SensorGeometry(Grid.for_scene(scene, dataset.voxel_size), np.asarray(sensor.directions, float),
                                  tuple(sensor.shape), float(sensor.max_range), graph.positions, graph.rotations)
        belief = belief_factory(None)(geometry)
        ranges = np.full(len(geometry.directions), 0.9 * geometry.max_range)
        ends = scan_ends(geometry.positions[0], geometry.rotations[0], geometry.directions, ranges)
        for _ in range(2):  # first: the scan marking kernel (twice: a large scan's marks are kept and
            # unpacked), which the other process calls once it has rendered its worlds
            belief.mark(geometry.positions[0], ends, np.arange(len(ranges)) % 2 == 0)
        belief.ig_nodes(np.arange(len(graph.positions)))
        belief.ig(graph.positions[:1], graph.rotations[:1])
        # a changed belief asked again: the incremental path's kernels (the index of a 2D
        # graph's rays by voxel, flagging the rays a change crosses); set by hand, so that the
        # update's kernels stay with the other process
        belief.set_probabilities(np.full(geometry.grid.size, 0.4), np.ones(geometry.grid.size, bool))
        belief.ig_nodes(np.arange(len(graph.positions)))


def warm_learners() -> None:
    """The kernels of every registered learner's trained policies (`Learner.warm_models`)."""
    from . import registry
    from .errors import HarnessError
    from .contracts.learner import is_learner

    for policy_id in registry.ids("policy"):
        try:
            cls = registry.resolve("policy", policy_id)
        except (HarnessError, ImportError):  # an optional dependency missing: nothing of it to run
            continue
        if is_learner(cls):
            cls.warm_models()


def default_budget() -> int:
    """The kernel threads of a run's workers with the default worker count (one per core):
    one thread each, the serial variants (on one core the run is in-process, one thread too)."""
    import numba

    from .running.workers import default_workers, kernel_threads

    workers = default_workers()
    return kernel_threads(workers) or numba.get_num_threads()


def every_budget() -> list[int]:
    """One thread and all of numba's: both variants, for runs in one process too."""
    import numba

    return sorted({1, numba.config.NUMBA_NUM_THREADS})


def _clamped(budgets) -> list[int]:
    import numba

    most = numba.config.NUMBA_NUM_THREADS
    return sorted({max(1, min(threads, most)) for threads in budgets})


def warm(budgets: list[int] | None = None) -> float:
    """Compile (or load) the kernels of each kernel budget of `budgets` (threads per
    process; default: `default_budget()`'s); returns the seconds it took."""
    started = time.perf_counter()
    for threads in _clamped(budgets or [default_budget()]):
        _warm(threads)
    return time.perf_counter() - started


def _warm(threads: int) -> None:
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        _warm_here(threads)
    finally:
        numba.set_num_threads(before)


def _warm_here(threads: int) -> None:
    # a helper that fails leaves its kernels to the episodes below, which compile what is missing
    helper = subprocess.Popen([sys.executable, "-m", "harness.warmup", "--part", "ig", "--threads", str(threads)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        from . import registry
        from .belief import belief_factory
        from .episode import run_episode
        from .contracts.problem import Problem
        from .spec.config import ProblemSpec
        from .running.preparation import warm_belief_kernels
        from .running.isolation import sensor_geometry
        from .sensing.instance import render_instance
        from .spec.suite import resolve_dataset

        instances = [render_instance(resolve_dataset(spec, None), 0) for spec in _tiny()]
        for instance in instances:  # the update's kernels, while the other process compiles the IG's
            warm_belief_kernels(sensor_geometry(instance), None, ig=False)
    finally:
        failed = helper.wait() != 0
    if failed:  # the helper's last part, done here
        warm_learners()
    heuristic = registry.resolve("policy", "rear_side_voxel")
    for instance in instances:
        warm_belief_kernels(sensor_geometry(instance), None)  # a policy process's arrays
        problem = Problem(ProblemSpec(kind="hidden_unc", T=3), instance.distances)
        for seed in (0, 1):  # an episode's read-only arrays; the second replays cached scans
            run_episode(heuristic(), instance, problem, seed, belief_factory(None))


def cold(budgets: list[int] | None = None) -> bool:
    """Whether a kernel a run compiles longest has no code in numba's cache for the
    current sources (numba keeps one index per kernel, emptied when its source changes),
    in the variant of a kernel budget of `budgets` (default: `default_budget()`'s)."""
    from .belief import ig_kernels, kernels
    from .compiled import ThreadedKernel
    from .sensing import surface

    for threads in _clamped(budgets or [default_budget()]):
        for kernel in (surface.surface_mask, kernels.integrate_marks, kernels.mark_scan, ig_kernels.ig_rays,
                       ig_kernels.ray_sequences):
            dispatcher = kernel.dispatcher(threads) if isinstance(kernel, ThreadedKernel) else kernel
            try:
                if not dispatcher._cache._cache_file._load_index():
                    return True
            except (AttributeError, OSError):  # a numba laid out otherwise: the run compiles as it goes
                return False
    return False


def warm_if_cold(say, threads: int | None = None) -> float:
    """Where the kernels are not cached (a set-up without its last step, a new checkout,
    a run in one process after a set-up that warmed the workers' variant), compile them
    here, once and on two cores, before a run's workers would each compile them: the
    variant of the workers' kernel budget of `threads` threads (None: this thread's, for a
    run in this process). Returns the seconds it took (0 when cached)."""
    if threads is None:
        import numba

        threads = numba.get_num_threads()
    if not cold([threads]):
        return 0.0
    say("compiling the kernels once for this machine (scripts/setup.sh does it in advance)")
    return warm([threads])


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m harness.warmup", description=__doc__.splitlines()[0])
    parser.add_argument("--all", action="store_true",
                        help="both variants: also the parallel one of runs in one process (--workers 1, the "
                             "Gymnasium environment) on a machine of several cores")
    parser.add_argument("--part", choices=["ig"], help=argparse.SUPPRESS)  # the second process of the warm-up
    parser.add_argument("--threads", type=int, default=1, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.part == "ig":
        import numba

        numba.set_num_threads(args.threads)
        warm_ig()
        warm_learners()
        sys.stdout.flush()
        os._exit(0)  # without the interpreter's teardown of numba and its compiled code (1-1.5 s)
    from .errors import HarnessError

    try:
        seconds = warm(every_budget() if args.all else None)
    except HarnessError as exc:  # a bad INFOGATHER_WORKERS, which sets the default run's budget
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    print(f"compiled kernels ready ({seconds:.1f} s)")


if __name__ == "__main__":
    main()
