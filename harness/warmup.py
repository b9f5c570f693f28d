"""Compile every compiled kernel a run uses, once per machine, into numba's on-disk cache
(beside the sources): the surface voxelisation, the belief update and the information-gain
kernels, for 3D and 2D grids, by rendering two tiny worlds and running a belief on them.
`scripts/setup.sh` runs it as its last step, so a newcomer's first run loads the kernels
instead of compiling them (and workers starting together do not all compile the same
ones); a run on a machine where it was not run compiles them itself, as before.

    python -m harness.warmup
"""

from __future__ import annotations

import time


def warm() -> float:
    """Compile (or load) the kernels; returns the seconds it took."""
    from . import registry
    from .belief import belief_factory
    from .config import DatasetSpec, PoseGraphSpec, ProblemSpec
    from .episode import run_episode
    from .problem import Problem
    from .running.forkserver import warm_belief_kernels
    from .running.isolation import sensor_geometry
    from .sensing.instance import render_instance
    from .suite import resolve_dataset

    started = time.perf_counter()
    tiny = [
        # the default 160x120 camera: scans that large are cached (packed marks) when replayed
        DatasetSpec(name="warm_3d", world="office_desk", test=1, pose_graph=PoseGraphSpec(kind="dome", n=6, radius=1.3)),
        DatasetSpec(name="warm_2d", world="parallel_lines", dimension=2, test=1, sensor={"kind": "planar_laser", "n_rays": 61},
                    pose_graph=PoseGraphSpec(kind="uniform", n=6, look="random", lo=(-4, -4, 0.5), hi=(4, 4, 0.5))),
    ]
    heuristic = registry.resolve("policy", "rear_side_voxel")
    for spec in tiny:
        instance = render_instance(resolve_dataset(spec, None), 0)
        warm_belief_kernels(sensor_geometry(instance), None)  # a policy process's arrays
        problem = Problem(ProblemSpec(kind="hidden_unc", T=3), instance.distances)
        for seed in (0, 1):  # an episode's read-only arrays; the second replays cached scans
            run_episode(heuristic(), instance, problem, seed, belief_factory(None))
    return time.perf_counter() - started


def main() -> None:
    print(f"compiled kernels ready ({warm():.1f} s)")


if __name__ == "__main__":
    main()
