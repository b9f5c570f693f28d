"""Report tables: best median in bold per dataset, missing cells marked, TeX escaped."""

from harness.reporting.tables import table_csv, table_md, table_tex

RECORDS = [
    {"dataset": "d_1", "policy": "a", "n": 3, "mean": 0.5, "median": 0.4, "ci_lo": 0.3, "ci_hi": 0.7,
     "final_mean": 0.5, "auc_mean": 0.25},
    {"dataset": "d_1", "policy": "b_x", "n": 3, "mean": 0.45, "median": 0.6, "ci_lo": 0.35, "ci_hi": 0.55,
     "final_mean": 0.45, "auc_mean": 0.3},
    {"dataset": "d_2", "policy": "a", "n": 3, "mean": 0.9, "median": 0.9, "ci_lo": 0.85, "ci_hi": 0.95,
     "final_mean": 0.9, "auc_mean": 0.6},
]


def test_markdown_bolds_best_median_and_marks_missing():
    text = table_md(RECORDS, ["d_1", "d_2"], ["a", "b_x"], 0.95)
    assert "| d_1 | [0.300, 0.700] | **[0.350, 0.550]** |" in text  # median decides, not mean
    assert "| d_2 | **[0.850, 0.950]** | - |" in text


def test_tex_is_booktabs_and_escaped():
    text = table_tex(RECORDS, ["d_1", "d_2"], ["a", "b_x"], 0.95)
    assert text.startswith(r"\begin{tabular}{lcc}") and r"\toprule" in text and r"\bottomrule" in text
    assert r"d\_1 & [0.300, 0.700] & \textbf{[0.350, 0.550]} \\" in text
    assert r"b\_x" in text and r"d\_2 & \textbf{[0.850, 0.950]} & -- \\" in text


def test_csv_is_long_format_with_fixed_precision():
    lines = table_csv(RECORDS).splitlines()
    assert lines[0] == ("dataset,policy,n,mean,median,ci_lo,ci_hi,final_mean,auc_mean,replicates,replicate_min,"
                        "replicate_max,visible_share")
    assert lines[1] == "d_1,a,3,0.500000,0.400000,0.300000,0.700000,0.500000,0.250000,1,0.500000,0.500000,nan"
