"""A trained policy's replicates (models trained with several seeds): the table's interval,
the comparisons and the aggregates resample them as well as the test worlds, and never
pool them as if they were more worlds."""

import numpy as np
import pytest

from harness.reporting import aggregate as agg
from harness.reporting.compare import comparisons, paired_runs
from harness.reporting.scores import score_matrix
from harness.reporting.stats import bootstrap_indices, t_interval
from harness.reporting.styles import policy_styles
from harness.reporting.tables import summary_table

WORLDS = 40


def rows(policy: str, runs: np.ndarray, dataset: str = "d") -> list[dict]:
    return [{"dataset": dataset, "policy": policy, "split": "test", "world_index": w, "replicate": r,
             "final_reward": float(v), "cumulative": [0.0, float(v)], "policy_spec": {"id": policy}}
            for r, run in enumerate(runs) for w, v in enumerate(run)]


def seeds_apart(offsets, noise: float = 0.01, seed: int = 0) -> np.ndarray:
    """Replicates that differ by a constant each (a retrain moves every world alike), over
    worlds that hardly differ: the spread is all in the training seeds."""
    rng = np.random.default_rng(seed)
    return np.array([0.5 + o + rng.normal(0, noise, WORLDS) for o in offsets])


def test_the_table_interval_covers_the_spread_across_training_seeds_not_the_worlds_alone():
    runs = seeds_apart([-0.15, -0.05, 0.0, 0.05, 0.15])
    (record,) = summary_table(rows("learner", runs), ["d"], ["learner"], method="bootstrap", seed=1)
    worlds_only = np.quantile(runs.mean(axis=0)[bootstrap_indices(WORLDS, seed=5)].mean(axis=1), [0.025, 0.975])
    assert worlds_only[1] - worlds_only[0] < 0.01  # resampling worlds alone: the seeds' spread is invisible
    assert record["ci_hi"] - record["ci_lo"] > 0.1  # two levels: it is what the interval is made of
    assert record["ci_lo"] < 0.45 and record["ci_hi"] > 0.55
    assert record["replicate_means"] == pytest.approx(runs.mean(axis=1).tolist())


def test_the_table_does_not_pool_replicates_as_worlds():
    runs = seeds_apart([-0.1, 0.1], noise=0.2, seed=2)
    for method in ("t", "bootstrap"):
        (record,) = summary_table(rows("learner", runs), ["d"], ["learner"], method=method, seed=1)
        assert record["n"] == WORLDS  # worlds, not replicates x worlds
        assert record["mean"] == pytest.approx(runs.mean())
        pooled = t_interval(runs.ravel())  # 80 "worlds": too narrow
        assert record["ci_hi"] - record["ci_lo"] > 1.2 * (pooled[1] - pooled[0])


def test_one_replicate_keeps_the_interval_it_had():
    column = np.random.default_rng(3).uniform(0.3, 0.9, WORLDS)
    (record,) = summary_table(rows("h", column[None, :]), ["d"], ["h"], method="t")
    assert (record["ci_lo"], record["ci_hi"]) == pytest.approx(t_interval(column))


def test_a_comparison_resamples_replicates_and_counts_them():
    learner = seeds_apart([0.02, 0.04, 0.06, -0.10, 0.05])  # one replicate of five is worse
    heuristic = seeds_apart([0.0], seed=9)
    record = paired_runs(learner, heuristic, seed=4)
    assert record["replicates"] == 5 and record["better_on"] == 4 and record["worse_on"] == 1
    assert record["verdict"] == "inconclusive"  # the retrain that failed is part of the verdict
    worlds_only = paired_runs(learner.mean(axis=0, keepdims=True), heuristic, seed=4)
    assert worlds_only["ci_lo"] > 0  # what one averaged model, resampled by worlds alone, would claim
    styles = policy_styles([("learner", "reward_agg"), ("heuristic", "average_entropy")])
    table = comparisons(rows("learner", learner) + rows("heuristic", heuristic), ["d"], styles)
    (best,) = [r for r in table if r["what"] == "learner vs heuristic"]
    assert (best["replicates"], best["better_on"], best["worse_on"]) == (5, 4, 1)
    assert best["ci_lo"] < 0 < best["ci_hi"] and best["verdict"] == "inconclusive"


def test_the_aggregates_resample_replicates_within_each_dataset():
    learner = [seeds_apart([-0.2, 0.0, 0.2], seed=s) for s in range(3)]
    one = [m.mean(axis=0, keepdims=True) for m in learner]
    (two_level,) = agg.aggregates([[m] for m in learner], ["learner"], n_boot=400, seed=1)
    (worlds_only,) = agg.aggregates([[m] for m in one], ["learner"], n_boot=400, seed=1)
    assert two_level["mean"][0] == pytest.approx(worlds_only["mean"][0])
    width = lambda r: r["mean"][2] - r["mean"][1]  # noqa: E731
    assert width(two_level) > 5 * width(worlds_only)
    assert two_level["n"] == 3 * 3 * WORLDS  # every (replicate, world) of every dataset


def test_probability_of_improvement_pairs_by_world_and_every_replicate_pair():
    a = np.array([[0.6, 0.2, 0.9], [0.1, 0.8, 0.9]])
    b = np.array([[0.5, 0.5, 0.9]])
    (ab, _) = agg.improvements([[a, b]], ["a", "b"], n_boot=50, seed=0)
    # world 0: 1 win 1 loss, world 1: 1 loss 1 win, world 2: 2 ties -> 3 of 6
    assert ab["probability"] == pytest.approx(0.5)
    shares = agg._dataset_share(a, b, np.array([[0, 0, 0]]), np.array([[0, 0]]), None)
    assert shares == pytest.approx([1.0])  # world 0 three times, replicate 0 twice: a ahead


def test_the_score_matrix_gives_the_replicates_in_order():
    runs = seeds_apart([0.0, 0.1])
    matrix = score_matrix(rows("learner", runs))
    np.testing.assert_allclose(matrix.runs("d", "learner"), runs)
