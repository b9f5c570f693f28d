"""A run from a checkout other than the installed one: its policy processes (sandboxed or
plain) import the harness and the plug-ins the run imports, never the installed copy."""

import json
import shutil
import sqlite3
import subprocess
import sys

import pytest

from tests.conftest import ROOT, TINY_SUITE

PACKAGES = ("harness", "heuristics", "learners", "oracles", "worlds")
# the checkout's `random` moves to the lowest unvisited node: not what the installed one does
CHANGED = ("\n\ndef _lowest(self, obs, world=None):\n    return int(obs.feasible.nonzero()[0][0])\n\n\n"
           "RandomPolicy.act = _lowest\n")


def run_from_checkout(source, tmp_path, isolation: str):
    checkout = tmp_path / "checkout"
    for name in PACKAGES:  # the compiled caches too (their stamps kept): nothing recompiles
        shutil.copytree(source / name, checkout / name, copy_function=shutil.copy2)
    policy = checkout / "heuristics" / "random_policy.py"
    policy.write_text(policy.read_text() + CHANGED)
    (tmp_path / "suite.yaml").write_text(TINY_SUITE + f"isolation: {isolation}\n")
    done = subprocess.run([sys.executable, "-m", "harness", "run", str(tmp_path / "suite.yaml"), "--results",
                           str(tmp_path / "r"), "--workers", "1", "--quiet"], cwd=checkout, capture_output=True,
                          text=True, timeout=600)
    db = sqlite3.connect(tmp_path / "r" / "tiny" / "episodes.sqlite")
    rows = db.execute("SELECT nodes FROM episodes WHERE policy = 'random' AND dataset = 'lines'").fetchall()
    db.close()
    return done, [json.loads(nodes) for (nodes,) in rows]


@pytest.mark.slow
@pytest.mark.parametrize("isolation", ["process", "sandbox"])
def test_policy_processes_run_the_checkout_the_run_imports(tmp_path, isolation):
    from harness.containment.bwrap import bwrap_status

    if isolation == "sandbox" and not bwrap_status()[0]:
        pytest.skip("bubblewrap cannot run here")
    done, episodes = run_from_checkout(ROOT, tmp_path, isolation)
    assert done.returncode == 0 and "failed" not in done.stdout, done.stdout[-1500:] + done.stderr[-1500:]
    assert len(episodes) == 3
    for nodes in episodes:  # the checkout's policy played: always the lowest unvisited node
        for t in range(1, len(nodes)):
            assert nodes[t] == min(set(range(20)) - set(nodes[:t])), nodes
