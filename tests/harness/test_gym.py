"""The Gymnasium environment: passes check_env in 2D and 3D, reproduces the harness's
worlds and episodes (a random agent's rewards are the `random` policy's), seeds through
reset, masks actions, and treats an infeasible action as a wasted step."""

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import harness.gym  # noqa: E402,F401  (registers the environments)
from harness.belief.features import feature_names  # noqa: E402
from harness.episode import run_episode  # noqa: E402
from harness.gym import make_from_suite  # noqa: E402
from harness.contracts.problem import Problem  # noqa: E402
from harness.registry import resolve  # noqa: E402
from harness.running.planning import plan  # noqa: E402
from harness.seeding import generator  # noqa: E402
from harness.sensing.instance import build_instance  # noqa: E402
from harness.spec.suite import load_suite  # noqa: E402


def _check(env):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded feature Box is reported as a warning
        check_env(env.unwrapped, skip_render_check=True)


def test_check_env_2d_and_3d():
    lines = gymnasium.make("infogather/ParallelLines-v0", dimension=2, worlds=2,
                           problem={"kind": "hidden_con", "T": 5, "budget": 8.0})
    _check(lines)
    assert lines.observation_space["features"].shape == (100, len(feature_names()))
    desk = gymnasium.make("infogather/OfficeDesk-v0", worlds=2, belief_grid=True,
                          pose_graph={"kind": "dome", "n": 12, "radius": 1.3})
    _check(desk)
    obs, _ = desk.reset(seed=0)
    assert obs["belief"].shape == desk.observation_space["belief"].shape
    assert desk.action_space.n == 12


def test_check_env_on_mesh_and_recorded_worlds(recorded_desk):
    from tests.conftest import bunny_path

    bunny = gymnasium.make("infogather/MeshFile-v0", worlds=2, params={"path": bunny_path()},
                           pose_graph={"kind": "dome", "n": 10})
    _check(bunny)
    recorded = gymnasium.make("infogather/TumRgbd-v0", worlds=2, params={"path": str(recorded_desk), "poses": 12})
    _check(recorded)
    first, _ = recorded.reset(seed=0, options={"world": 0})
    second, _ = recorded.reset(seed=0, options={"world": 1})  # another draw of frames from the recording
    assert recorded.action_space.n == 12 and not np.array_equal(first["features"], second["features"])


def test_random_agent_matches_the_harness_random_policy(tiny_suite):
    resolved = load_suite(tiny_suite)
    with pytest.raises(ValueError, match="allow_test=True"):
        gymnasium.make("infogather/Suite-v0", suite=str(tiny_suite), dataset="lines", split="test")
    env = gymnasium.make("infogather/Suite-v0", suite=str(tiny_suite), dataset="lines", split="test", allow_test=True)
    units = [u for u in plan(resolved) if u.policy == "random" and u.dataset == "lines"]
    assert len(units) == 3
    for unit in units:
        dataset = resolved.datasets[unit.dataset_index]
        instance = build_instance(dataset, unit.world_seed)
        expected = run_episode(resolve("policy", "random")(), instance, Problem(dataset.problem, instance.distances),
                               unit.episode_seed)
        obs, info = env.reset(options={"world": unit.world_index})
        assert info["world_seed"] == unit.world_seed
        rng, rewards, done = generator(unit.episode_seed), [], False
        while not done:
            candidates = np.flatnonzero(obs["action_mask"])
            obs, reward, done, truncated, info = env.step(int(candidates[rng.integers(len(candidates))]))
            rewards.append(reward)
            assert not truncated
        assert rewards == expected.rewards[:len(rewards)]
        assert info["coverage"] == pytest.approx(expected.final_reward, abs=0)


def test_seeding_masking_and_wasted_steps():
    env = gymnasium.make("infogather/Blocks-v0", dimension=2, worlds=5, problem={"kind": "hidden_unc", "T": 3})
    first, info_a = env.reset(seed=4)
    again, info_b = env.reset(seed=4)
    assert info_a["world"] == info_b["world"]
    assert all(np.array_equal(first[k], again[k]) for k in first)
    worlds = {env.reset(seed=s)[1]["world"] for s in range(12)}
    assert len(worlds) > 1  # the seed picks the world
    obs, info = env.reset(seed=4)
    current = info["node"]
    assert obs["action_mask"][current] == 0
    assert not obs["features"][current].any()  # an infeasible row is zero padding
    obs, reward, done, _, info = env.step(current)  # infeasible: the robot stays, the step counts
    assert (reward, info["invalid_action"], info["t"], info["node"]) == (0.0, True, 1, current)
    steps = 1
    while not done:
        obs, reward, done, _, info = env.step(int(np.flatnonzero(obs["action_mask"])[0]))
        steps += 1
    assert steps == 3 and info["t"] == 3
    with pytest.raises(RuntimeError):
        env.step(0)


def test_budget_ends_the_episode_when_nothing_is_reachable():
    env = gymnasium.make("infogather/ParallelLines-v0", dimension=2, worlds=1,
                         problem={"kind": "hidden_con", "T": 50, "budget": 3.0})
    obs, info = env.reset(seed=0)
    done = False
    while not done:
        feasible = np.flatnonzero(obs["action_mask"])
        distances = env.unwrapped.episode.graph.distances[info["node"], feasible]
        obs, _, done, _, info = env.step(int(feasible[np.argmax(distances)]))  # the farthest: spends fast
    assert info["t"] < 50 and not obs["action_mask"].any() and info["travel"] <= 3.0 + 1e-9


def test_bad_world_option():
    env = gymnasium.make("infogather/ParallelLines-v0", dimension=2, worlds=2)
    with pytest.raises(ValueError, match="world index in 0..1"):
        env.reset(options={"world": 5})
    with pytest.raises(ValueError, match="world index in 0..1"):
        env.reset(options={"world": True})  # not world 1


def test_a_bad_root_seed_is_named():
    with pytest.raises(ValueError, match="root_seed must be an integer"):
        gymnasium.make("infogather/ParallelLines-v0", dimension=2, worlds=2, root_seed=-1)


def test_a_0d_integer_array_is_a_step_not_a_wasted_one():
    env = gymnasium.make("infogather/ParallelLines-v0", dimension=2, worlds=2)
    obs, info = env.reset(seed=1)
    action = np.array(int(np.flatnonzero(obs["action_mask"])[0]))
    assert env.action_space.contains(action)
    _, _, _, _, info = env.step(action)
    assert not info["invalid_action"] and info["node"] == int(action)


def test_a_suite_without_the_dataset_is_refused(tiny_suite):
    with pytest.raises(ValueError, match="has no dataset 'nope'"):
        make_from_suite(tiny_suite, "nope")


@pytest.mark.parametrize("world, dimension, pose_graph", [
    ("parallel_lines", 2, {"kind": "uniform", "n": 30, "look": "random", "lo": [-4, -4, 0.5], "hi": [4, 4, 0.5]}),
    ("office_desk", 3, {"kind": "dome", "n": 12, "radius": 1.3})])
def test_the_measurement_keys_are_the_sensors_ranges_points_and_pose(world, dimension, pose_graph):
    """`measurement=True`: check_env passes, and each step's keys are what the sensor
    returned at the node stepped to: its ranges in the image's shape, the rays' ends in
    the world frame (the instance's own hit points) and the node's pose."""
    env = harness.gym.make_builtin(world, dimension=dimension, worlds=2, pose_graph=pose_graph, measurement=True,
                                   problem={"kind": "hidden_unc", "T": 4})
    _check(env)
    instance = env._instance(1)
    assert env.observation_space["ranges"].shape == tuple(instance.image_shape)
    obs, info = env.reset(seed=3, options={"world": 1})
    for _ in range(3):
        node = info["node"]
        assert obs["ranges"].shape == tuple(instance.image_shape) and obs["ranges"].dtype == np.float32
        np.testing.assert_array_equal(obs["ranges"].ravel(), np.minimum(instance.ranges[node], instance.max_range))
        np.testing.assert_array_equal(obs["hit"].ravel() == 1, instance.hit_kind[node] >= 0)
        np.testing.assert_allclose(obs["points"], instance.hit_points(node), atol=1e-5)
        np.testing.assert_allclose(obs["pose"][:3, :3], instance.rotations[node], atol=1e-6)
        np.testing.assert_allclose(obs["pose"][:3, 3], instance.positions[node], atol=1e-6)
        assert env.observation_space.contains(obs)
        obs, _, done, _, info = env.step(int(np.flatnonzero(obs["action_mask"])[0]))
        if done:
            break


def test_the_training_example_learns_an_agent_that_beats_random_on_other_train_worlds():
    """examples/gym_training.py: a forest fitted on random roll-outs' step rewards, played
    greedily, covers more than a random agent on train worlds it was not fitted on."""
    import importlib.util

    from tests.conftest import ROOT

    spec = importlib.util.spec_from_file_location("gym_training", ROOT / "examples" / "gym_training.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    trained, random = example.main(fit=4, held_out=4)
    assert trained > random + 0.05
