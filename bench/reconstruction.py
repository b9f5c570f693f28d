"""Benchmark the reconstruction scores an episode task computes after its last step: the
Chamfer distance and F-score after every step (`reconstruction_steps`, what is stored)
against the final pair alone (`reconstruction`), per episode, on the quickstart's 3D desk
(T=10 from the start: 11 nodes, 40x30 depth images as in the tests and 160x120) and 2D
lines (T=10).

    .venv/bin/python bench/reconstruction.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.sensing.instance import build_instance  # noqa: E402
from harness.sensing.reconstruction import reconstruction, reconstruction_steps  # noqa: E402
from harness.spec.config import DatasetSpec, PoseGraphSpec  # noqa: E402
from harness.spec.suite import resolve_dataset  # noqa: E402

EPISODES = 20


def datasets():
    desk = {"kind": "dome", "n": 30, "radius": 1.3, "elevation": [20, 65]}
    yield "3D desk, 160x120", DatasetSpec(name="d", world="office_desk", test=1, pose_graph=desk,
                                           sensor={"kind": "depth_camera", "width": 160, "height": 120})
    yield "3D desk, 40x30", DatasetSpec(name="d", world="office_desk", test=1, pose_graph=desk,
                                         sensor={"kind": "depth_camera", "width": 40, "height": 30})
    yield "2D lines", DatasetSpec(name="l", world="parallel_lines", dimension=2, test=1,
                                  pose_graph=PoseGraphSpec(kind="uniform", n=80, look="random",
                                                           lo=(-4.5, -4.5, 0.5), hi=(4.5, 4.5, 0.5)))


def per_episode_ms(fn, instance, episodes) -> float:
    fn(instance, episodes[0])  # warm
    start = time.perf_counter()
    for nodes in episodes:
        fn(instance, nodes)
    return (time.perf_counter() - start) / len(episodes) * 1000


def main() -> None:
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as cache:
        for name, spec in datasets():
            instance = build_instance(resolve_dataset(spec, None), 0, Path(cache))
            episodes = [list(rng.choice(instance.n_nodes, 11, replace=False)) for _ in range(EPISODES)]
            steps = per_episode_ms(reconstruction_steps, instance, episodes)
            final = per_episode_ms(reconstruction, instance, episodes)
            print(f"{name}: after every step {steps:5.1f} ms per episode, final only {final:5.1f} ms "
                  f"({EPISODES} episodes of 11 nodes)")


if __name__ == "__main__":
    main()
