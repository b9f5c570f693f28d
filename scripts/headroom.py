"""Headroom of a dataset's problem settings, measured on its TRAIN worlds only: for each
value of one setting, the clairvoyant oracle's final reward minus `random`'s, paired by
world, with a 95% CI. This is how the paper suites' "variant" settings (a binding budget,
a shorter horizon) are chosen without looking at a test world.

    .venv/bin/python scripts/headroom.py SUITE DATASET KEY=V1,V2,... [--worlds N]

KEY is `T` or `budget` (the dataset's problem). Example:
    .venv/bin/python scripts/headroom.py suites/paper/desk_3d.yaml office_desk budget=3,5,8,12
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    from harness import registry
    from harness.episode import run_episode
    from harness.contracts.problem import Problem
    from harness.reporting.stats import t_interval
    from harness.running.planning import worlds
    from harness.seeding import derive_seed
    from harness.sensing.instance import build_instance
    from harness.spec.suite import load_suite

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suite")
    parser.add_argument("dataset")
    parser.add_argument("setting", help="T=... or budget=..., comma-separated values")
    parser.add_argument("--worlds", type=int, default=20, help="train worlds to measure on (the first N)")
    parser.add_argument("--cache", default=str(ROOT / "results" / ".cache" / "instances"))
    args = parser.parse_args()
    key, _, values = args.setting.partition("=")
    if key not in ("T", "budget"):
        parser.error(f"the setting must be T or budget (got {key!r})")
    resolved = load_suite(args.suite)
    names = [d.name for d in resolved.datasets]
    if args.dataset not in names:
        parser.error(f"no dataset {args.dataset!r} in the suite (it has {names})")
    index = names.index(args.dataset)
    dataset = resolved.datasets[index]
    train = [w for w in worlds(resolved, "train") if w.dataset_index == index][: args.worlds]
    instances = [build_instance(dataset, w.seed, Path(args.cache)) for w in train]
    oracle_id = "oracle_gcb" if dataset.problem.budget is not None else "oracle_greedy"
    print(f"{args.dataset}: {len(instances)} train worlds, oracle {oracle_id}; headroom = oracle - random")
    for text in values.split(","):
        value = int(text) if key == "T" else float(text)
        spec = dataset.problem.model_copy(update={key: value})
        gaps = []
        for w, instance in zip(train, instances):
            problem = Problem(spec, instance.distances)
            seed = derive_seed(resolved.suite.seed, "headroom", w.index)
            scores = [run_episode(registry.resolve("policy", p)(), instance, problem, seed).final_reward
                      for p in ("random", oracle_id)]
            gaps.append(scores[1] - scores[0])
        lo, hi = t_interval(np.array(gaps))
        print(f"  {key}={value}: headroom {np.mean(gaps):.3f} [{lo:.3f}, {hi:.3f}]")


if __name__ == "__main__":
    main()
