import numpy as np
import pytest
from scipy import stats as sps

from harness.reporting.stats import curve_band, summarize, t_interval


def bootstrap_interval(scores, seed=0):
    record = summarize(scores, method="bootstrap", seed=seed)
    return record["ci_lo"], record["ci_hi"]


@pytest.mark.parametrize("seed", range(5))
def test_intervals_contain_the_mean(seed):
    scores = np.random.default_rng(seed).uniform(0, 1, size=7)
    for lo, hi in (t_interval(scores), bootstrap_interval(scores, seed=seed)):
        assert lo <= scores.mean() <= hi


def test_t_interval_matches_scipy():
    scores = np.array([0.2, 0.4, 0.5, 0.9])
    lo, hi = t_interval(scores, 0.95)
    ref = sps.t.interval(0.95, 3, loc=scores.mean(), scale=sps.sem(scores))
    assert (lo, hi) == pytest.approx(ref)


def test_wider_at_higher_confidence_and_single_score():
    scores = np.array([0.1, 0.5, 0.3])
    assert np.ptp(t_interval(scores, 0.99)) > np.ptp(t_interval(scores, 0.9))
    assert t_interval(np.array([0.4])) == (0.4, 0.4)
    assert summarize(np.array([0.2, 0.4]))["median"] == pytest.approx(0.3)


def test_bootstrap_is_seeded():
    scores = np.arange(10) / 10
    assert bootstrap_interval(scores, seed=3) == bootstrap_interval(scores, seed=3)


def test_curve_band_shapes():
    curves = np.cumsum(np.random.default_rng(0).uniform(0, 0.1, size=(5, 11)), axis=1)
    mean, lo, hi = curve_band(curves)
    assert mean.shape == (11,) and np.all(lo <= mean) and np.all(mean <= hi)


def test_report_bootstrap_is_paired_and_seeded():
    from harness.reporting.tables import summary_table

    rng = np.random.default_rng(0)
    rows = [{"dataset": d, "policy": p, "split": "test", "world_index": w,
             "final_reward": float(rng.uniform()) + (0.1 if p == "b" else 0.0)}
            for d in ("x", "y") for p in ("a", "b") for w in range(8)]
    first = summary_table(rows, ["x", "y"], ["a", "b"], method="bootstrap", seed=5)
    again = summary_table(list(reversed(rows)), ["x", "y"], ["a", "b"], method="bootstrap", seed=5)
    assert first == again  # order of the rows does not matter, the seed does
    other = summary_table(rows, ["x", "y"], ["a", "b"], method="bootstrap", seed=6)
    assert first != other
    for record in first:
        assert record["ci_lo"] <= record["mean"] <= record["ci_hi"]
    t_records = summary_table(rows, ["x", "y"], ["a", "b"], method="t", seed=5)
    assert [r["mean"] for r in t_records] == [r["mean"] for r in first]


def test_the_bootstrap_is_paired_across_policies():
    """Within a dataset every policy is resampled with the same worlds: a policy that scores
    a constant 0.1 more on every world gets an interval shifted by exactly 0.1."""
    from harness.reporting.tables import summary_table

    rng = np.random.default_rng(0)
    scores = rng.uniform(0.2, 0.7, 15)
    rows = [{"dataset": "d", "policy": p, "split": "test", "world_index": w, "final_reward": s + shift}
            for p, shift in (("a", 0.0), ("b", 0.1)) for w, s in enumerate(scores)]
    a, b = summary_table(rows, ["d"], ["a", "b"], method="bootstrap", seed=1)
    assert b["ci_lo"] - a["ci_lo"] == pytest.approx(0.1, abs=1e-12)
    assert b["ci_hi"] - a["ci_hi"] == pytest.approx(0.1, abs=1e-12)


def test_the_p_value_iqm_and_ranks_agree_with_scipy_stats():
    """The report's t-test p-value, its interquartile mean and the learners' average ranks
    and Spearman correlation are computed without scipy.stats (most of a second to import
    in every report and training); they give scipy.stats' numbers."""
    from harness.reporting.aggregate import iqm
    from harness.reporting.compare import _t_p_value
    from learners.diagnostics import spearman
    from learners.rollins import average_ranks

    rng = np.random.default_rng(7)
    for n in (2, 3, 4, 7, 20, 101):
        values = rng.normal(0.1, 1.0, n)
        tied = np.round(values, 0)  # ties
        assert _t_p_value(values) == pytest.approx(sps.ttest_1samp(values, 0.0).pvalue, rel=1e-12)
        assert iqm(values) == float(sps.trim_mean(values, 0.25))
        np.testing.assert_array_equal(average_ranks(tied), sps.rankdata(tied))
        if np.ptp(tied) > 0:
            assert spearman(tied, values) == pytest.approx(sps.spearmanr(tied, values).statistic, abs=1e-12)
