"""What the clairvoyant oracle does on a budgeted parallel-lines dataset that a learner does
not, measured on VALIDATION worlds only (the last quarter of the train split, which no
learner rolled in on; never a test world): its travel pacing (budget used by each quarter
of the horizon, steps taken before the budget runs out), which faces of the two walls it
covers (each wall's outer face and the face toward the other wall), and where a learner's
choices disagree with the oracle's along the oracle's own trajectory (the reward-to-go
the learner's action gives up, by quarter of the horizon, and how much farther it moves).

    .venv/bin/python scripts/diagnose_budget.py SUITE DATASET RESULTS_FOLDER LABEL [LABEL ...]

Each LABEL is a policy of the suite trained or tuned in RESULTS_FOLDER (its stored model,
every replicate of it); the oracle is `oracle_gcb`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.belief import belief_factory  # noqa: E402
from harness.contracts.learner import split_indices  # noqa: E402
from harness.contracts.problem import Problem  # noqa: E402
from harness.episode import Episode, play_episode  # noqa: E402
from harness.registry import resolve  # noqa: E402
from harness.running.policies import make_policy  # noqa: E402
from harness.seeding import derive_seed, generator  # noqa: E402
from harness.sensing.instance import render_instance  # noqa: E402
from harness.sensing.voxels import unpack_bits  # noqa: E402
from harness.spec.suite import load_suite  # noqa: E402
from oracles.gcb import q_values  # noqa: E402

FACES = ("outer", "inner")


def face_masks(instance) -> dict[str, np.ndarray]:
    """Each surface voxel's face: the wall it is nearest, and whether it faces the other
    wall (`inner`) or away (`outer`)."""
    bodies = instance.scene_json["bodies"]
    grid = instance.grid
    ix, iy, _ = np.unravel_index(instance.surface, grid.shape)
    xy = np.stack([grid.lo[0] + (ix + 0.5) * grid.voxel_size, grid.lo[1] + (iy + 0.5) * grid.voxel_size], axis=1)
    centres = np.array([b["position"][:2] for b in bodies])
    normal = np.array([-np.sin(bodies[0]["yaw"]), np.cos(bodies[0]["yaw"])])
    offset = (xy[:, None, :] - centres[None, :, :]) @ normal  # (S, 2): signed distance to each wall's plane
    nearest = np.argmin(np.abs(offset), axis=1)
    toward = np.sign((centres[1 - nearest] - centres[nearest]) @ normal)  # where the other wall lies
    inner = np.sign(offset[np.arange(len(xy)), nearest]) == toward
    return {"inner": inner, "outer": ~inner}


def covered_mask(instance, nodes) -> np.ndarray:
    """Which surface voxels the visited `nodes` cover."""
    return unpack_bits(np.bitwise_or.reduce(instance.covered[list(nodes)], axis=0), instance.n_surface)[0]


def episode_record(instance, problem_spec, policy, seed: int, belief_spec, clairvoyant: bool) -> dict:
    played = play_episode(policy, instance, problem_spec, seed, belief_spec, clairvoyant)
    nodes = played.nodes
    travel = np.concatenate([[0.0], np.cumsum(instance.distances[nodes[:-1], nodes[1:]])])  # after each step
    horizon, budget = problem_spec.T, problem_spec.budget
    at = {q: travel[min(len(travel) - 1, q * horizon // 4)] / budget for q in (1, 2, 3)}
    covered, faces = covered_mask(instance, nodes), face_masks(instance)
    visible = covered_mask(instance, range(instance.n_nodes))
    record = {"reward": played.final_reward, "steps": played.steps, "travel": travel[-1] / budget,
              **{f"travel_q{q}": v for q, v in at.items()}}
    for face in FACES:
        seen = visible & faces[face]
        record[f"{face}_covered"] = float((covered & seen).sum() / max(seen.sum(), 1))
    return record


def disagreement(instance, problem: Problem, learner, oracle, seed: int, belief_spec) -> list[dict]:
    """Along the oracle's trajectory: at each state, the reward-to-go the learner's choice
    gives up against the oracle's and the extra distance it would move."""
    episode = Episode(instance, problem, True, belief_factory(belief_spec))
    learner.reset(generator(seed), episode.graph, Problem(problem.spec, episode.graph.distances))
    oracle.reset(generator(seed), episode.graph, Problem(problem.spec, episode.graph.distances))
    out = []
    while not episode.done:
        chosen, best = episode.act(learner, False), episode.act(oracle, True)
        state, truth = episode.state, episode.ground_truth()
        q = q_values(truth, state.current, state.visited, state.travel, problem.horizon - state.t,
                     np.array([best, chosen]))
        d = problem.distances[state.current]
        out.append({"t": state.t, "regret": float(q[0] - q[1]), "agree": chosen == best,
                    "extra_distance": float(d[chosen] - d[best])})
        episode.step(best)
    return out


def stored_policies(results: Path, label: str, dataset: str) -> list:
    """The trained (or tuned) policies of `label` on `dataset`, every replicate."""
    training = json.loads((results / "manifest.json").read_text())["training"]
    names = sorted(name for name in training if name == f"{label}@{dataset}" or name.startswith(f"{label}@{dataset}#"))
    if not names:
        raise SystemExit(f"{results}: no stored model of {label!r} on {dataset!r}")
    return [make_policy(None, str(results / "models" / f"{training[name]['model']}.joblib")) for name in names]


def summary(name: str, records: list[dict]) -> str:
    keys = list(records[0])
    return f"{name:<22}" + " ".join(f"{np.mean([r[k] for r in records]):>10.3f}" for k in keys)


def main() -> None:
    suite, dataset_name, results, labels = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3]), sys.argv[4:]
    resolved = load_suite(suite)
    dataset = next(d for d in resolved.datasets if d.name == dataset_name)
    if dataset.problem.budget is None:
        raise SystemExit(f"{dataset_name}: not a budgeted dataset")
    _, validation = split_indices(dataset.train, 0.25)
    worlds = [render_instance(dataset, derive_seed(resolved.suite.seed, "world", dataset.name, "train", i))
              for i in validation]
    belief = resolved.suite.belief
    print(f"{dataset_name}: {len(worlds)} validation worlds (train indices {validation[0]}..{validation[-1]}), "
          f"T = {dataset.problem.T}, B = {dataset.problem.budget:g} m")
    oracle_cls = resolve("policy", "oracle_gcb")
    policies = {"oracle_gcb": [(oracle_cls, True)]}
    for label in labels:
        policies[label] = [(policy, False) for policy in stored_policies(results, label, dataset.name)]
    header = None
    for name, members in policies.items():
        for k, (policy, clairvoyant) in enumerate(members):
            records = []
            for w, world in enumerate(worlds):
                played = policy() if isinstance(policy, type) else policy
                records.append(episode_record(world, dataset.problem, played, derive_seed(0, "diagnose", w), belief,
                                              clairvoyant))
            if header is None:
                header = f"{'policy':<22}" + " ".join(f"{key:>10}" for key in records[0])
                print(header)
            print(summary(f"{name}#{k}" if len(members) > 1 else name, records))
    print("\nalong the oracle's trajectory: reward-to-go given up (regret), agreement, extra metres, by quarter of T")
    for label in labels:
        for k, (learner, _) in enumerate(policies[label]):
            rows = []
            for w, world in enumerate(worlds):
                rows += disagreement(world, Problem(dataset.problem, world.distances), learner, oracle_cls(),
                                     derive_seed(0, "diagnose", w), belief)
            parts = []
            for q in range(4):
                part = [r for r in rows if q * dataset.problem.T // 4 <= r["t"] < (q + 1) * dataset.problem.T // 4]
                if part:
                    mean = {key: np.mean([r[key] for r in part]) for key in ("regret", "agree", "extra_distance")}
                    parts.append(f"Q{q + 1}: regret {mean['regret']:.4f} agree {mean['agree']:.2f} "
                                 f"extra {mean['extra_distance']:+.2f} m")
            print(f"{label}#{k}: " + "; ".join(parts))


if __name__ == "__main__":
    main()
