"""A table cell's numbers are those of the suite entry that bears its label: swapping or
changing the names of policies (or datasets) between two runs into one results folder
relabels the stored episodes by what ran them, and never puts one policy's numbers under
another's name; a stored episode whose spec is not its unit's is refused."""

import csv
import json
import sqlite3

from harness.cli import main

SUITE = """
name: labels
seed: 5
problem: {kind: hidden_unc, T: 4}
datasets:
  - name: DATASET
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 20, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
    sensor: {kind: planar_laser, n_rays: 61}
    test: 3
policies:
  - {id: random, name: FIRST}
  - {id: oracle_greedy, name: SECOND}
"""


def _suite(folder, first="p1", second="p2", dataset="lines"):
    path = folder / "suite.yaml"
    path.write_text(SUITE.replace("FIRST", first).replace("SECOND", second).replace("DATASET", dataset))
    return path


def _table(results):
    with open(results / "labels" / "table.csv") as f:
        return {(r["dataset"], r["policy"]): (r["n"], r["mean"]) for r in csv.DictReader(f)}


def _run(suite, results, capsys):
    code = main(["run", str(suite), "--results", str(results), "--workers", "1", "--quiet"])
    return code, capsys.readouterr()


def test_swapped_and_renamed_policies_keep_their_own_numbers(tmp_path, capsys):
    results = tmp_path / "r"
    assert _run(_suite(tmp_path), results, capsys)[0] == 0
    before = _table(results)
    random, oracle = before[("lines", "p1")], before[("lines", "p2")]
    assert random != oracle
    # the names swapped: random is now p2, the oracle p1, nothing runs again
    assert _run(_suite(tmp_path, first="p2", second="p1"), results, capsys)[0] == 0
    assert _table(results) == {("lines", "p2"): random, ("lines", "p1"): oracle}
    # a new name for the oracle: its stored episodes count under it, all 3 of them
    assert _run(_suite(tmp_path, first="p1", second="greedy"), results, capsys)[0] == 0
    assert _table(results) == {("lines", "p1"): random, ("lines", "greedy"): oracle}
    # a renamed dataset has other world seeds: new episodes, under the new name
    assert _run(_suite(tmp_path, dataset="other"), results, capsys)[0] == 0
    assert {d for d, _ in _table(results)} == {"other"}


def test_a_stored_episode_run_by_another_spec_is_refused(tmp_path, capsys):
    results = tmp_path / "r"
    suite = _suite(tmp_path)
    assert _run(suite, results, capsys)[0] == 0
    db = sqlite3.connect(results / "labels" / "episodes.sqlite")
    unit, spec = db.execute("SELECT unit_id, policy_spec FROM episodes WHERE policy = 'p1' LIMIT 1").fetchone()
    db.execute("UPDATE episodes SET policy_spec = ? WHERE unit_id = ?",
               (json.dumps(dict(json.loads(spec), id="oracle_greedy")), unit))
    db.commit()
    db.close()
    before = (results / "labels" / "table.csv").read_bytes()
    code, out = _run(suite, results, capsys)
    assert code == 2
    assert unit in out.err and "oracle_greedy" in out.err and len(out.err.strip().splitlines()) == 1
    assert (results / "labels" / "table.csv").read_bytes() == before


def test_a_policy_with_no_stored_episode_is_named_as_incomplete(tmp_path, capsys):
    (tmp_path / "raising.py").write_text(
        "from harness import registry\nfrom harness.contracts.policy import Policy\n\n\n"
        "class Raises(Policy):\n    def act(self, obs, world=None):\n        raise RuntimeError('no')\n\n\n"
        "registry.register('policy', 'raises', 'raising:Raises', 'always raises')\n")
    path = _suite(tmp_path)
    path.write_text(path.read_text() + "  - {id: raises}\nplugins: [raising]\n")
    code, out = _run(path, tmp_path / "r", capsys)
    assert code == 1
    assert "incomplete: lines/raises (0/3)" in out.err
    assert ("lines", "raises") not in _table(tmp_path / "r")
