"""End to end: the quickstart suite through the CLI, as a user runs it."""

import csv

import pytest

from tests.conftest import ROOT, run_cli


@pytest.mark.slow
def test_quickstart_oracle_beats_random(tmp_path):
    done = run_cli("run", ROOT / "suites" / "quickstart.yaml", "--results", tmp_path, "--quiet", as_user=True)
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "quickstart" / "table.csv") as f:
        records = list(csv.DictReader(f))
    by = {(r["dataset"], r["policy"]): float(r["mean"]) for r in records}
    datasets = {r["dataset"] for r in records}
    assert len(datasets) == 3
    for dataset in datasets:
        assert by[(dataset, "oracle_greedy")] > by[(dataset, "random")], dataset
    again = run_cli("run", ROOT / "suites" / "quickstart.yaml", "--results", tmp_path, "--quiet", as_user=True)
    assert "0 run now" in again.stdout
