"""Paired comparisons pair by world id: shuffled rows give the same numbers, a positional
pairing would not, and a named pair whose test worlds differ is a one-line error."""

import sqlite3

import numpy as np
import pytest

from harness.cli import main
from harness.reporting.compare import ComparisonError, comparisons, paired
from harness.reporting.styles import policy_styles
from tests.conftest import TINY_SUITE

STYLES = policy_styles([("random", "random"), ("rear_side_voxel", "rear_side_voxel"), ("reward_agg", "reward_agg"),
                        ("oracle_greedy", "oracle_greedy")])


def _rows(seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for policy, level in (("random", 0.5), ("rear_side_voxel", 0.7), ("reward_agg", 0.75), ("oracle_greedy", 0.9)):
        for world in range(12):
            rows.append({"dataset": "d", "split": "test", "policy": policy, "world_index": world,
                         "final_reward": float(np.clip(level + 0.1 * np.sin(world) + rng.normal(0, 0.02), 0, 1))})
    return rows


def test_shuffled_rows_give_the_same_comparisons():
    rows = _rows()
    shuffled = [rows[i] for i in np.random.default_rng(1).permutation(len(rows))]
    assert comparisons(rows, ["d"], STYLES) == comparisons(shuffled, ["d"], STYLES)
    whats = [(c["what"], c["a"], c["b"]) for c in comparisons(rows, ["d"], STYLES)]
    assert whats == [("learner vs heuristic", "reward_agg", "rear_side_voxel"),
                     ("headroom", "oracle_greedy", "random")]


def test_pairing_is_by_world_id_not_by_position():
    a = {w: 0.1 * w for w in range(8)}
    b = {w: 0.1 * w - 0.05 for w in reversed(range(8))}  # same worlds, listed the other way round
    result = paired(a, b)
    assert result["mean"] == pytest.approx(0.05) and result["ci_hi"] - result["ci_lo"] < 1e-9
    by_position = paired(dict(enumerate(a.values())), dict(enumerate(b.values())))
    assert by_position["ci_hi"] - by_position["ci_lo"] > 0.3  # what pairing by position would have said
    assert paired(a, b, method="bootstrap", seed=3)["mean"] == pytest.approx(0.05)


def test_a_named_pair_on_different_worlds_is_refused():
    rows = [r for r in _rows() if not (r["policy"] == "random" and r["world_index"] == 3)]
    with pytest.raises(ComparisonError, match="cannot pair 'reward_agg' with 'random'"):
        comparisons(rows, ["d"], STYLES, named=[("reward_agg", "random")])
    automatic = comparisons(rows, ["d"], STYLES)
    assert automatic[1]["what"] == "headroom" and automatic[1]["verdict"].startswith("incomplete")


def test_report_of_mismatched_worlds_exits_2_with_one_line(tmp_path, capsys):
    suite = tmp_path / "s.yaml"
    suite.write_text(TINY_SUITE + "report: {compare: [[random, oracle_greedy]]}\n")
    assert main(["run", str(suite), "--results", str(tmp_path / "r"), "--workers", "1", "--quiet"]) == 0
    assert "random" in (tmp_path / "r" / "tiny" / "compare.md").read_text()
    db = sqlite3.connect(tmp_path / "r" / "tiny" / "episodes.sqlite")
    db.execute("DELETE FROM episodes WHERE rowid IN (SELECT rowid FROM episodes WHERE policy = 'random' "
               "AND dataset = 'lines' LIMIT 1)")
    db.commit()
    db.close()
    capsys.readouterr()
    code = main(["report", str(tmp_path / "r" / "tiny")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "report.compare: cannot pair 'random'" in err, err


def test_an_unknown_name_in_compare_is_refused(tmp_path, capsys):
    suite = tmp_path / "s.yaml"
    suite.write_text(TINY_SUITE + "report: {compare: [[random, oracle_gredy]]}\n")
    code = main(["run", str(suite), "--results", str(tmp_path / "r"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "report.compare[0]: unknown policy name id 'oracle_gredy'" in err
    assert "did you mean 'oracle_greedy'" in err


def test_a_saturated_dataset_gives_no_verdict():
    from harness.reporting.stats import SATURATED

    rows = [r for r in _rows() if r["policy"] != "oracle_greedy"]
    # an oracle a hair above random on every world: the headroom is below the threshold
    rows += [dict(r, policy="oracle_greedy", final_reward=r["final_reward"] + SATURATED / 2)
             for r in rows if r["policy"] == "random"]
    records = comparisons(rows, ["d"], STYLES, named=[("reward_agg", "random")])
    room = next(r for r in records if r["what"] == "headroom")
    assert room["mean"] == pytest.approx(SATURATED / 2) and room["verdict"] == "better"
    assert all(r["verdict"].startswith("saturated: no verdict (") for r in records if r["what"] != "headroom")
    wide = comparisons(_rows(), ["d"], STYLES, named=[("reward_agg", "random")])
    assert not any(r["verdict"].startswith("saturated") for r in wide)


def test_a_named_pair_is_refused_on_every_dataset_not_just_the_first():
    rows = [r for r in _rows() if r["policy"] != "reward_agg"] + [dict(r, dataset="e") for r in _rows()]
    rows = [r for r in rows if not (r["dataset"] == "e" and r["policy"] == "random" and r["world_index"] == 3)]
    with pytest.raises(ComparisonError, match="on 'e'"):  # d, where reward_agg does not run, comes first
        comparisons(rows, ["d", "e"], STYLES, named=[("reward_agg", "random")], absent={"d": {"reward_agg"}})


def test_a_belief_only_reference_splits_the_oracles_lead_into_information_and_features():
    from harness.reporting.gaps import FEATURES, INFORMATION, gap_md, gaps

    styles = policy_styles([("random", "random"), ("rear_side_voxel", "rear_side_voxel"),
                            ("reward_agg", "reward_agg"), ("oracle_hallucinating", "oracle_hallucinating"),
                            ("oracle_greedy", "oracle_greedy")])
    levels = {"random": 0.5, "rear_side_voxel": 0.7, "reward_agg": 0.75, "oracle_hallucinating": 0.8,
              "oracle_greedy": 0.9}
    rows = [{"dataset": "d", "split": "test", "policy": p, "world_index": w, "final_reward": level + 0.01 * w}
            for p, level in levels.items() for w in range(6)]
    records = comparisons(rows, ["d"], styles)
    by_what = {r["what"]: r for r in records}
    # the headroom stays the clairvoyant oracle's; the reference is neither a learner nor an oracle
    assert (by_what["headroom"]["a"], by_what["learner vs heuristic"]["a"]) == ("oracle_greedy", "reward_agg")
    assert (by_what[INFORMATION]["a"], by_what[INFORMATION]["b"]) == ("oracle_greedy", "oracle_hallucinating")
    assert (by_what[FEATURES]["a"], by_what[FEATURES]["b"]) == ("oracle_hallucinating", "reward_agg")
    assert by_what[INFORMATION]["mean"] == pytest.approx(0.1) and by_what[FEATURES]["mean"] == pytest.approx(0.05)
    (gap,) = gaps(records)
    assert gap["information_share"] == pytest.approx(0.1 / 0.15)
    assert "| d | +0.100 [+0.100, +0.100] | +0.050 [+0.050, +0.050] | +0.050" in gap_md(records)
    # a reference below the learner splits nothing: no share
    below = [dict(r, final_reward=r["final_reward"] - 0.1) if r["policy"] == "oracle_hallucinating" else r
             for r in rows]
    (gap,) = gaps(comparisons(below, ["d"], styles))
    assert np.isnan(gap["information_share"])


def test_the_learner_is_chosen_on_validation_worlds_and_compared_with_every_heuristic():
    """Picking both arms by their test means is optimistic for both: the learner is the one
    of best validation score (train split), and it meets every heuristic."""
    rng = np.random.default_rng(5)
    levels = {"random": 0.5, "average_entropy": 0.6, "rear_side_voxel": 0.7, "reward_agg": 0.72, "qval_agg": 0.8,
              "oracle_greedy": 0.9}
    styles = policy_styles([(p, p) for p in levels])
    rows = [{"dataset": "d", "split": "test", "policy": p, "world_index": w,
             "final_reward": level + rng.normal(0, 0.01)} for p, level in levels.items() for w in range(10)]
    chosen = comparisons(rows, ["d"], styles, validation={"d": {"reward_agg": 0.9, "qval_agg": 0.7}})
    pairs = [(r["a"], r["b"], r["chosen_by"]) for r in chosen if r["what"] == "learner vs heuristic"]
    assert pairs == [("reward_agg", "average_entropy", "validation"), ("reward_agg", "rear_side_voxel", "validation")]
    by_test = comparisons(rows, ["d"], styles)  # no validation record: the test mean, and said so
    assert {(r["a"], r["chosen_by"]) for r in by_test if r["what"] == "learner vs heuristic"} == {("qval_agg",
                                                                                                 "test mean")}
