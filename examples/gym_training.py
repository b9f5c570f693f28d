"""Train a small agent against the Gymnasium environment with scikit-learn, then play it.

The agent regresses the reward of a step (the normalised coverage gain) on the feature
vector of the node stepped to, from random roll-outs on train worlds, and then moves to
the feasible node of highest predicted gain. Train worlds only: worlds 0..fit-1 to fit,
the next ones to compare it with a random agent (the test split stays unseen).

    .venv/bin/python examples/gym_training.py [--fit 6] [--held-out 4]
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np
from sklearn.ensemble import RandomForestRegressor

import harness.gym  # noqa: F401  (registers the environments)

ENV = "infogather/ParallelLines-v0"
KWARGS = dict(dimension=2, problem={"kind": "hidden_unc", "T": 10}, worlds=40,
              pose_graph={"kind": "uniform", "n": 60, "look": "random", "lo": [-4.5, -4.5, 0.5], "hi": [4.5, 4.5, 0.5]})


def random_rollouts(env, worlds, rng) -> tuple[np.ndarray, np.ndarray]:
    """(features of the node stepped to, reward of the step) over random roll-outs."""
    x, y = [], []
    for world in worlds:
        for _ in range(4):
            obs, _ = env.reset(seed=int(rng.integers(2**31)), options={"world": world})
            done = False
            while not done:
                action = int(rng.choice(np.flatnonzero(obs["action_mask"])))
                row = obs["features"][action]
                obs, reward, done, _, _ = env.step(action)
                x.append(row)
                y.append(reward)
    return np.array(x), np.array(y)


class GreedyOnPredictedGain:
    """Moves to the feasible node whose features predict the largest coverage gain."""

    def __init__(self, model):
        self.model = model

    def __call__(self, obs: dict) -> int:
        predicted = self.model.predict(obs["features"])
        return int(np.argmax(np.where(obs["action_mask"] == 1, predicted, -np.inf)))


def play(env, agent, worlds, rng) -> float:
    """Mean final coverage of `agent` (obs -> action; None: random) over `worlds`."""
    finals = []
    for world in worlds:
        obs, info = env.reset(seed=int(rng.integers(2**31)), options={"world": world})
        done = False
        while not done:
            action = agent(obs) if agent else int(rng.choice(np.flatnonzero(obs["action_mask"])))
            obs, _, done, _, info = env.step(action)
        finals.append(info["coverage"])
    return float(np.mean(finals))


def main(fit: int = 6, held_out: int = 4, seed: int = 0) -> tuple[float, float]:
    env = gymnasium.make(ENV, **KWARGS)
    rng = np.random.default_rng(seed)
    x, y = random_rollouts(env, range(fit), rng)
    model = RandomForestRegressor(n_estimators=30, min_samples_leaf=3, random_state=seed).fit(x, y)
    worlds = range(fit, fit + held_out)  # train-split worlds the model did not see
    trained, random = play(env, GreedyOnPredictedGain(model), worlds, rng), play(env, None, worlds, rng)
    print(f"{len(y)} steps from random roll-outs on {fit} train worlds; on {held_out} other train worlds: "
          f"trained agent {trained:.3f}, random {random:.3f} mean final coverage")
    return trained, random


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fit", type=int, default=6)
    parser.add_argument("--held-out", type=int, default=4)
    main(**{k.replace("-", "_"): v for k, v in vars(parser.parse_args()).items()})
