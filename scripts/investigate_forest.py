"""Why do Average Entropy and Occlusion Aware score below `random` on the 3D Poisson forest?
Runs them, `random` and Rear Side Voxel on TRAIN worlds of the spectrum suite's 3D forest
(Hidden-Unc), with the default metric semantics and with Isler et al.'s (`rpg_ig`), and
prints per policy: the mean final reward, and what the chosen views looked at (share of
their rays that hit nothing within range, share that hit a tree or the ground, mean range
of the rays that hit) -- the diagnosis, measured offline from the instances.

    .venv/bin/python scripts/investigate_forest.py [--worlds N]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
POLICIES = ("random", "average_entropy", "occlusion_aware", "rear_side_voxel")


def main() -> None:
    from harness import registry
    from harness.belief import belief_factory
    from harness.spec.config import BeliefSpec
    from harness.episode import run_episode
    from harness.contracts.problem import Problem
    from harness.running.planning import worlds
    from harness.seeding import derive_seed
    from harness.sensing.instance import HIT_NONE, build_instance
    from harness.spec.suite import load_suite

    parser = argparse.ArgumentParser()
    parser.add_argument("--worlds", type=int, default=15)
    parser.add_argument("--dataset", default="forest_3d_unc")
    parser.add_argument("--p-miss", type=float, default=None, help="the belief's p_miss (default: the suite's)")
    args = parser.parse_args()
    resolved = load_suite(ROOT / "suites" / "paper" / "spectrum.yaml")
    index = [d.name for d in resolved.datasets].index(args.dataset)
    dataset = resolved.datasets[index]
    train = [w for w in worlds(resolved, "train") if w.dataset_index == index][: args.worlds]
    cache = ROOT / "results" / ".cache" / "instances"
    instances = [build_instance(dataset, w.seed, cache) for w in train]
    print(f"{args.dataset}: {len(instances)} train worlds, T={dataset.problem.T}, "
          f"|A|={len(instances[0].positions)}, sensor range {instances[0].max_range:.1f} m")
    extra = {} if args.p_miss is None else {"p_miss": args.p_miss}
    for semantics in (None, "rpg_ig"):
        factory = belief_factory(BeliefSpec(semantics=semantics, **extra))
        print(f"semantics: {semantics or 'default'}{f', p_miss {args.p_miss}' if extra else ''}")
        for policy_id in POLICIES:
            finals, nothing, ranges = [], [], []
            for w, instance in zip(train, instances):
                result = run_episode(registry.resolve("policy", policy_id)(), instance,
                                     Problem(dataset.problem, instance.distances),
                                     derive_seed(resolved.suite.seed, "forest", w.index), factory)
                finals.append(result.final_reward)
                for node in result.nodes[1:]:
                    hit = instance.hit_kind[node] != HIT_NONE
                    nothing.append(1.0 - hit.mean())
                    if hit.any():
                        ranges.append(float(np.asarray(instance.ranges[node])[hit].mean()))
            print(f"  {policy_id:<16} final {np.mean(finals):.3f}   chosen views: rays hitting nothing "
                  f"{np.mean(nothing):.2f}, mean range of hits {np.mean(ranges):.2f} m")


if __name__ == "__main__":
    main()
