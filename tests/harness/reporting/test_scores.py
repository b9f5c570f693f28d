"""The one score matrix: every report part pairs policies by world id, so a policy that
misses a world is missing there and the table's bootstrap stays paired."""

import numpy as np
import pytest

from harness.reporting.compare import comparisons
from harness.reporting.scores import score_matrix
from harness.reporting.styles import policy_styles
from harness.reporting.tables import summary_table
from harness.reporting.stats import bootstrap_indices
from harness.seeding import derive_seed


def rows_of(values: dict, dataset: str = "d") -> list[dict]:
    return [{"dataset": dataset, "policy": p, "split": "test", "world_index": w, "final_reward": v,
             "cumulative": [0.0, v], "visible_share": 0.5 + 0.01 * w, "chamfer": 0.02 + 0.001 * w, "fscore": 0.9 * v}
            for p, by_world in values.items() for w, v in by_world.items()]


def test_a_policy_missing_a_world_keeps_the_bootstrap_paired_by_world_id():
    rng = np.random.default_rng(0)
    a = {w: float(x) for w, x in enumerate(rng.uniform(0.3, 0.9, 12))}
    b = {w: a[w] + 0.05 for w in a if w not in (0, 5)}  # b never ran worlds 0 and 5
    rows = rows_of({"a": a, "b": b})
    records = {r["policy"]: r for r in summary_table(rows, ["d"], ["a", "b"], method="bootstrap", seed=3)}
    draws = bootstrap_indices(12, seed=derive_seed(3, "bootstrap", "d"))  # one draw of world ids for both
    for policy, values in (("a", a), ("b", b)):
        column = np.array([values.get(w, np.nan) for w in range(12)])
        drawn = column[draws]
        means = np.nansum(drawn, axis=1) / (~np.isnan(drawn)).sum(axis=1)
        assert records[policy]["n"] == len(values)
        assert records[policy]["ci_lo"] == pytest.approx(np.quantile(means, 0.025), abs=1e-12)
        assert records[policy]["ci_hi"] == pytest.approx(np.quantile(means, 0.975), abs=1e-12)
        assert records[policy]["mean"] == pytest.approx(np.mean(list(values.values())))


def test_the_rows_order_does_not_matter_and_the_comparison_pairs_by_id():
    a = {w: 0.5 + 0.01 * w for w in range(8)}
    b = {w: a[w] + 0.1 for w in range(8)}
    rows = rows_of({"a": a, "b": b})
    shuffled = [rows[i] for i in np.random.default_rng(1).permutation(len(rows))]
    assert summary_table(rows, ["d"], ["a", "b"]) == summary_table(shuffled, ["d"], ["a", "b"])
    matrix = score_matrix(shuffled)
    assert matrix.worlds("d") == list(range(8))
    np.testing.assert_allclose(matrix.column("d", "b") - matrix.column("d", "a"), 0.1)
    styles = policy_styles([("a", "random"), ("b", "average_entropy")])
    named = comparisons(matrix, ["d"], styles, named=[("b", "a")])
    pair = next(r for r in named if r["what"] == "named")
    assert pair["mean"] == pytest.approx(0.1) and pair["ci_lo"] == pytest.approx(0.1)


def test_scores_csv_gives_back_every_score_bit_for_bit_and_the_same_comparisons(tmp_path):
    from harness.reporting.scores import read_scores, scores_csv

    rng = np.random.default_rng(4)
    values = {"a": {w: float(x) for w, x in enumerate(rng.uniform(0.2, 0.9, 9))},
              "b": {w: float(x) for w, x in enumerate(rng.uniform(0.2, 0.9, 9))}}
    rows = rows_of(values, "d1") + rows_of({"a": {w: v for w, v in values["b"].items() if w != 3}}, "d2")
    matrix = score_matrix(rows)
    (tmp_path / "scores.csv").write_text(scores_csv(matrix))
    back = read_scores(tmp_path / "scores.csv")
    assert back.scores == matrix.scores  # every measure, exact floats, world ids kept (3 missing)
    assert back.scores[("d1", "a")]["surface"][(0, 2)] == values["a"][2] * 0.52  # the final reward x the share
    styles = policy_styles([("a", "random"), ("b", "average_entropy")])
    assert comparisons(back, ["d1"], styles, named=[("b", "a")]) == comparisons(matrix, ["d1"], styles,
                                                                              named=[("b", "a")])


def test_a_file_that_is_not_a_scores_csv_is_refused_naming_the_line(tmp_path):
    from harness.reporting.scores import SCORES_HEADER, read_scores

    (tmp_path / "table.csv").write_text("dataset,policy,n,mean\n")
    with pytest.raises(ValueError, match="not a scores.csv"):
        read_scores(tmp_path / "table.csv")
    (tmp_path / "scores.csv").write_text(SCORES_HEADER + "\nd,a,0,0,0.5,0.4,0.3,0.4,-0.02\nd,a,0,one,0.5,0.4,0.3,0.4,-0.02\n")
    with pytest.raises(ValueError, match=r"scores.csv:3"):
        read_scores(tmp_path / "scores.csv")


def test_a_scores_csv_written_before_a_measure_existed_reads_it_as_nan(tmp_path):
    import math

    from harness.reporting.scores import read_scores

    (tmp_path / "scores.csv").write_text("dataset,policy,replicate,world_index,final_reward,coverage_auc\n"
                                         "d,a,1,0,0.5,0.4\n")
    cell = read_scores(tmp_path / "scores.csv").scores[("d", "a")]
    assert cell["final"] == {(1, 0): 0.5} and cell["auc"] == {(1, 0): 0.4}
    assert math.isnan(cell["surface"][(1, 0)])
    (tmp_path / "scores.csv").write_text("dataset,policy,replicate,world_index,final_reward,final_reward\n")
    with pytest.raises(ValueError, match="not a scores.csv"):
        read_scores(tmp_path / "scores.csv")


def test_a_datasets_subset_holds_all_of_its_scores_and_curves_and_nothing_else():
    rows = rows_of({"a": {0: 0.4, 1: 0.6}, "b": {0: 0.5}}, "d") + rows_of({"a": {0: 0.9}}, "e")
    whole = score_matrix(rows)
    part = whole.subset("d")  # what a worker drawing d's figures is sent
    for table in ("scores", "curves"):
        mine = {k: v for k, v in getattr(whole, table).items() if k[0] == "d"}
        assert getattr(part, table).keys() == mine.keys() == {("d", "a"), ("d", "b")}
        for key, by_world in mine.items():
            assert str(getattr(part, table)[key]) == str(by_world)
    assert part.curve_list("d", "a")[1].tolist() == [0.0, 0.6]


def test_a_scores_csv_written_before_replicates_reads_as_replicate_zero(tmp_path):
    from harness.reporting.scores import read_scores

    (tmp_path / "scores.csv").write_text("dataset,policy,world_index,final_reward,coverage_auc\nd,a,4,0.5,0.25\n")
    back = read_scores(tmp_path / "scores.csv")
    assert back.replicates("d", "a") == [0] and back.values("d", "a", "auc") == {4: 0.25}


def test_replicates_are_kept_apart_and_a_world_scores_their_mean():
    rows = [dict(r, replicate=k) for k, shift in ((0, 0.0), (1, 0.2)) for r in rows_of({"a": {0: 0.4 + shift, 1: 0.6}})]
    matrix = score_matrix(rows)
    assert matrix.replicates("d", "a") == [0, 1]
    np.testing.assert_allclose(matrix.runs("d", "a"), [[0.4, 0.6], [0.6, 0.6]])
    assert matrix.values("d", "a") == pytest.approx({0: 0.5, 1: 0.6})


def test_the_best_median_is_in_bold_only_where_it_leads_the_runner_up():
    from harness.reporting.compare import leads
    from harness.reporting.tables import table_md

    rng = np.random.default_rng(7)
    base = {w: float(x) for w, x in enumerate(rng.uniform(0.3, 0.8, 10))}
    noise = rng.normal(0, 0.02, 10)
    values = {"tie": {"a": base, "b": {w: base[w] + noise[w] for w in base}},  # medians apart, no paired lead
              "lead": {"a": base, "b": {w: base[w] + 0.1 for w in base}}}
    rows = [r for d, by_policy in values.items() for r in rows_of(by_policy, d)]
    records = summary_table(rows, list(values), ["a", "b"])
    lead = leads(score_matrix(rows), records, list(values))
    assert set(lead["tie"][:2]) == {"a", "b"} and lead["tie"][2] is False and lead["lead"] == ("b", "a", True)
    text = table_md(records, list(values), ["a", "b"], 0.95, lead=lead)
    tie_row = next(line for line in text.splitlines() if line.startswith("| tie |"))
    lead_row = next(line for line in text.splitlines() if line.startswith("| lead |"))
    assert "**" not in tie_row and tie_row.count("(tie)") == 2
    assert lead_row.count("**") == 2 and "(tie)" not in lead_row
    assert "neither is in bold" in text
