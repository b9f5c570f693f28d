"""`oracle_hallucinating`: a posterior over a bank of prior worlds from the measurements
alone. With a finite prior it finds the true world and then plays as the clairvoyant greedy
oracle; a bank of the test world itself is the clairvoyant greedy episode; a flat
likelihood is the prior-mean policy; the weights are the stated likelihood; and the bank
never holds a test world."""

import numpy as np
import pytest

from harness import registry
from harness.spec.config import DatasetSpec, PoseGraphSpec, ProblemSpec
from harness.episode import Episode, run_episode
from harness.errors import FairnessError
from harness.contracts.learner import TrainSplit
from harness.contracts.params import Params
from harness.contracts.problem import Problem
from harness.contracts.scene import Body, Scene
from harness.seeding import derive_seed
from harness.sensing.instance import instance_key, render_instance
from harness.spec.suite import resolve_dataset
from harness.contracts.world import WorldGenerator
from oracles import bank
from oracles.gcb import GCBOracle
from oracles.greedy import GreedyOracle
from oracles.hallucinating import HallucinatingOracle, HallucinatingPolicy, Settings
from tests.conftest import dataset_2d

# a world generator whose prior is finite: K fixed scenes, one drawn per seed
PLACES = [((1.6, 0.2, 0.5), (0.5, 1.4, 1.0)), ((-1.5, 0.8, 0.5), (1.2, 0.5, 1.0)), ((0.3, -1.7, 0.5), (0.8, 0.8, 1.0))]


def _finite(rng, params, dimension):
    position, size = PLACES[int(rng.integers(len(PLACES)))]
    scene = Scene((Body("box", size, position, role="target"), Body("box", (0.3, 0.3, 1.0), (-1.8, -1.8, 0.5))),
                  (-3.0, -3.0, 0.0), (3.0, 3.0, 1.5))
    return scene.to_2d() if dimension == 2 else scene


FINITE = WorldGenerator(generate=_finite, Params=Params, pose_graph={2: {"kind": "uniform", "n": 30}},
                        voxel_size={2: 0.1})
registry.register("world", "_finite_prior", "tests.oracles.test_hallucinating:FINITE", "K fixed worlds")


def _dataset(kind="hidden_unc", budget=None):
    return resolve_dataset(DatasetSpec(name="finite", world="_finite_prior", dimension=2, test=1, train=12,
                                       problem=ProblemSpec(kind=kind, T=6, budget=budget),
                                       sensor={"kind": "planar_laser", "n_rays": 91},
                                       pose_graph=PoseGraphSpec(kind="uniform", n=30, look="random",
                                                                lo=(-2.8, -2.8, 0.5), hi=(2.8, 2.8, 0.5))), None)


def _split(dataset, seeds, test_keys=frozenset()):
    return TrainSplit(tuple(render_instance(dataset, s) for s in seeds), frozenset(test_keys), dataset=dataset)


def _scene_of(dataset, seed):
    return render_instance(dataset, seed).scene_fingerprint


def test_a_finite_prior_finds_the_true_world_and_then_plays_as_the_clairvoyant_greedy_oracle():
    dataset = _dataset()
    train = _split(dataset, range(12))
    assert len({i.scene_fingerprint for i in train}) == len(PLACES)  # every world of the prior is in the bank
    policy = HallucinatingOracle(bank_size=12, floor=0.01, validation_worlds=0).fit(train, dataset.problem).policy_
    steps_told = []
    for seed in (100, 101, 102, 103):
        test = render_instance(dataset, seed)
        assert test.key not in {w.key for w in policy.worlds}
        episode = Episode(test, Problem(dataset.problem, test.distances))
        policy.reset(np.random.default_rng(0), episode.graph, Problem(dataset.problem, episode.graph.distances))
        same = np.array([i.scene_fingerprint == test.scene_fingerprint for i in train])
        told_apart = None
        while not episode.done:
            obs = episode.observation()
            action = policy.act(obs)
            mass_on_truth = policy.weights[same].sum()
            if told_apart is None and mass_on_truth > 1 - 1e-9:
                told_apart = obs.t
            if told_apart is not None:  # from then on: all weight on the true world, the greedy oracle's play
                assert mass_on_truth > 1 - 1e-9, f"seed {seed}, step {obs.t}: weight {mass_on_truth} on the truth"
                gains = GreedyOracle.q_values(episode.ground_truth(), np.arange(test.n_nodes))
                gains[~obs.feasible] = -1
                if (gains == gains.max()).sum() == 1:  # a unique best node: the greedy oracle's own choice
                    assert action == GreedyOracle().act(obs, episode.ground_truth())
                else:  # ties (all covered, say): the posterior's last traces pick among equally good nodes
                    assert gains[action] == gains.max()
            episode.step(action)
        steps_told.append(told_apart)
    assert all(t is not None and t <= 2 for t in steps_told), steps_told
    assert 0 in steps_told  # some start scans tell the worlds apart at once


def test_a_bank_of_the_test_world_itself_is_the_clairvoyant_greedy_episode():
    dataset = dataset_2d("parallel_lines", 40, n_rays=91)
    for seed in (3, 4):
        test = render_instance(dataset, seed)
        problem = Problem(ProblemSpec(kind="hidden_unc", T=8), test.distances)
        policy = HallucinatingPolicy(dataset, [bank.BankWorld(seed, test.key)], Settings(0.1, 0.05, 2048, 4, 8))
        mine = run_episode(policy, test, problem, 0)
        clairvoyant = run_episode(GreedyOracle(), test, problem, 0)
        assert mine.nodes == clairvoyant.nodes
        assert mine.cumulative == clairvoyant.cumulative


def test_a_flat_likelihood_is_the_prior_mean_policy():
    dataset = _dataset()
    seeds = [s for s in range(12)][:6]
    train = _split(dataset, seeds)
    policy = HallucinatingOracle(bank_size=6, floor=1.0, validation_worlds=0).fit(train, dataset.problem).policy_
    test = render_instance(dataset, 100)
    episode = Episode(test, Problem(dataset.problem, test.distances))
    policy.reset(np.random.default_rng(0), episode.graph, Problem(dataset.problem, episode.graph.distances))
    # the bank rendered at the test world's nodes, independently of the policy
    views = [render_instance(dataset, s, graph=test.pose_graph()) for s in seeds]
    covered = [v.covered[test.start].copy() for v in views]
    while not episode.done:
        obs = episode.observation()
        action = policy.act(obs)
        assert np.allclose(policy.weights, 1 / len(seeds))
        mean = np.mean([[int(np.bitwise_count(v.covered[a] & ~c).sum()) / v.visible_count for a in range(test.n_nodes)]
                        for v, c in zip(views, covered)], axis=0)
        mean[~obs.feasible] = -1
        assert action == int(np.argmax(mean))
        episode.step(action)
        for v, c in zip(views, covered):
            c |= v.covered[action]


def test_weights_are_the_stated_likelihood_for_two_bank_worlds():
    observed = np.array([1.0, 2.0, 6.5, 0.4], np.float32)
    bank_ranges = np.array([[1.0, 2.1, 6.0, 0.4], [1.3, 2.0, 3.0, 0.4]], np.float32)
    tol, floor = 0.1, 0.05

    def l(error):  # per-ray likelihood, by hand
        return (1 - floor) * np.exp(-0.5 * (error / tol) ** 2) + floor

    # max range 6: the observed 6.5 counts as 6
    first = np.log(l(0.0)) + np.log(l(0.1)) + np.log(l(0.0)) + np.log(l(0.0))
    second = np.log(l(0.3)) + np.log(l(0.0)) + np.log(l(3.0)) + np.log(l(0.0))
    got = bank.log_likelihood(observed, bank_ranges, tol, floor, 6.0)
    assert got == pytest.approx([first, second], rel=1e-5)
    w = bank.normalised(got)
    assert w == pytest.approx([1 / (1 + np.exp(second - first)), 1 / (1 + np.exp(first - second))], rel=1e-6)
    # a second measurement multiplies in: the log weights add
    twice = bank.normalised(got + got)
    assert twice[0] == pytest.approx(1 / (1 + np.exp(2 * (second - first))), rel=1e-6)


def test_the_bank_never_holds_a_test_world():
    dataset = _dataset()
    fresh_key = instance_key(dataset, derive_seed(0, "bank", "fresh", 1))
    train = _split(dataset, range(4), test_keys={fresh_key})
    with pytest.raises(FairnessError, match="test worlds"):
        HallucinatingOracle(bank="fresh", bank_size=3, random_state=0).fit(train, dataset.problem)
    fitted = HallucinatingOracle(bank="fresh", bank_size=1, random_state=0).fit(train, dataset.problem)
    assert fitted.policy_.worlds[0].key != fresh_key
    # a train split that holds a test world is refused before any bank is drawn
    with pytest.raises(FairnessError):
        _split(dataset, range(2), test_keys={render_instance(dataset, 1).key})


def test_validation_worlds_stay_out_of_the_bank():
    dataset = _dataset()
    train = _split(dataset, range(8))
    fitted = HallucinatingOracle(bank_size=50, validation_worlds=2).fit(train, dataset.problem)
    assert {w.key for w in fitted.policy_.worlds} == {i.key for i in train.instances[:6]}
    assert fitted.history_[0]["validation_worlds"] == [i.key for i in train.instances[6:]]
    assert 0.0 < fitted.history_[0]["validation"] <= 1.0


def test_hidden_con_takes_the_best_expected_reward_to_go_among_the_top_actions():
    dataset = dataset_2d("blocks", 40, n_rays=91)
    test = render_instance(dataset, 5)
    problem = Problem(ProblemSpec(kind="hidden_con", T=6, budget=12.0), test.distances)
    everything = HallucinatingPolicy(dataset, [bank.BankWorld(5, test.key)], Settings(0.1, 0.05, 2048, 4, 10_000))
    episode = Episode(test, problem)
    everything.reset(np.random.default_rng(0), episode.graph, problem)
    while not episode.done:
        obs = episode.observation()
        action = everything.act(obs)
        feasible = np.flatnonzero(obs.feasible)
        q = GCBOracle.q_values(episode.ground_truth(), feasible)
        assert q[list(feasible).index(action)] == pytest.approx(q.max())  # the bank is the world: Q is exact
        # with one top action it is the best expected one-step gain
        one = HallucinatingPolicy(dataset, [bank.BankWorld(5, test.key)], Settings(0.1, 0.05, 2048, 4, 1))
        one.reset(np.random.default_rng(0), episode.graph, problem)
        gains = GreedyOracle.q_values(episode.ground_truth(), feasible)
        assert one.act(obs) == feasible[int(np.argmax(gains))] or gains.max() == 0
        episode.step(action)


def test_the_gain_and_ratio_shortlist_halves_by_gain_and_fills_by_gain_per_metre():
    from types import SimpleNamespace

    positions = np.array([0.0, 1.0, 2.0, 4.0, 8.0, 0.5, 3.0])
    graph = SimpleNamespace(distances=np.abs(positions[:, None] - positions[None, :]))
    obs = SimpleNamespace(graph=graph, current=0)
    gains = np.array([0.0, 0.10, 0.30, 0.50, 0.90, 0.08, 0.20])  # per metre: 0.10 0.15 0.125 0.1125 0.16 0.067
    feasible = np.arange(1, 7)
    policy = HallucinatingPolicy(None, [], Settings(0.1, 0.05, 64, 2, 4, "gain_and_ratio"))
    assert list(policy.shortlist(obs, gains, feasible)) == [4, 3, 5, 2]  # by gain 4, 3; then per metre 5, 2
    policy = HallucinatingPolicy(None, [], Settings(0.1, 0.05, 64, 2, 4, "gain"))
    assert list(policy.shortlist(obs, gains, feasible)) == [4, 3, 2, 6]


def test_the_posterior_multiplies_the_likelihoods_of_every_measurement_so_far():
    dataset = _dataset()
    seeds = list(range(5))
    policy = HallucinatingOracle(bank_size=5, floor=0.3, tolerance=0.5, validation_worlds=0).fit(_split(dataset, seeds),
                                                                           dataset.problem).policy_
    test = render_instance(dataset, 104)
    episode = Episode(test, Problem(dataset.problem, test.distances))
    policy.reset(np.random.default_rng(0), episode.graph, Problem(dataset.problem, episode.graph.distances))
    views = [render_instance(dataset, s, graph=test.pose_graph()) for s in seeds]
    while not episode.done:
        obs = episode.observation()
        action = policy.act(obs)
        log_w = np.zeros(len(views))
        for m in obs.measurements:
            log_w += bank.log_likelihood(m.ranges, np.stack([v.ranges[m.node] for v in views]), 0.5, 0.3,
                                         test.max_range)
        assert policy.weights == pytest.approx(bank.normalised(log_w), rel=1e-9, abs=1e-12)
        episode.step(action)
    assert policy.weights.max() < 1 - 1e-6  # a soft likelihood: the test is not decided by one world
