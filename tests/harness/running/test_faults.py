"""Faults: a run killed with SIGKILL at random moments, then resumed, ends with exactly
the table of an uninterrupted run; Ctrl-C stops cleanly; the store is never corrupt."""

import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.conftest import ROOT, TINY_SUITE

FAULT_SUITE = TINY_SUITE.replace("    test: 3\n", "    test: 6\n").replace(
    "  - id: oracle_greedy\n", "  - id: oracle_greedy\n  - id: rear_side_voxel\n  - id: average_entropy\n")


def _default_sigint():
    """Ctrl-C as in a terminal: a test run started in the background by a shell without job
    control inherits SIGINT ignored, and Python then never raises KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(suite, results, cache, extra_path=None):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), extra_path and str(extra_path)])))
    return subprocess.Popen([sys.executable, "-m", "harness", "run", str(suite), "--results", str(results),
                             "--cache", str(cache), "--workers", "2", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=ROOT,
                            start_new_session=True, preexec_fn=_default_sigint)


def _stored(db_path) -> int:
    try:
        db = sqlite3.connect(db_path, timeout=0.1)
        try:
            return db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:  # not created yet
        return 0


def integrity(db_path):
    db = sqlite3.connect(db_path)
    try:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        return db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
    finally:
        db.close()


@pytest.mark.slow
def test_kill_and_resume_gives_the_uninterrupted_table(write_suite, tmp_path):
    suite = write_suite(FAULT_SUITE)
    reference = start(suite, tmp_path / "ref", tmp_path / "ref_cache")
    assert reference.wait(timeout=300) == 0
    expected = (tmp_path / "ref" / "tiny" / "table.csv").read_bytes()
    total = integrity(tmp_path / "ref" / "tiny" / "episodes.sqlite")

    rng = np.random.default_rng(20261214)  # the kill moments, reproducible
    counts = []
    for delay in rng.uniform(1.0, 7.0, size=4):
        run = start(suite, tmp_path / "killed", tmp_path / "killed_cache")
        time.sleep(delay)
        os.killpg(run.pid, signal.SIGKILL)  # the run and its workers, without warning
        run.wait(timeout=60)
        db = tmp_path / "killed" / "tiny" / "episodes.sqlite"
        if db.exists():
            counts.append(integrity(db))
    assert counts == sorted(counts)  # finished episodes are never lost
    final = start(suite, tmp_path / "killed", tmp_path / "killed_cache")
    out, err = final.communicate(timeout=300)
    assert final.returncode == 0, err.decode()
    assert (tmp_path / "killed" / "tiny" / "table.csv").read_bytes() == expected
    assert integrity(tmp_path / "killed" / "tiny" / "episodes.sqlite") == total
    stored_before = counts[-1] if counts else 0
    assert f"{total - stored_before} run now" in out.decode()


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


@pytest.mark.slow
def test_workers_exit_when_the_main_process_is_killed_alone(write_suite, tmp_path):
    """As the out-of-memory killer does: only the main process dies. Its workers (and with
    them their policy sandboxes) must not live on holding memory."""
    run = start(write_suite(FAULT_SUITE), tmp_path / "r", tmp_path / "c")
    deadline = time.time() + 120
    while _stored(tmp_path / "r" / "tiny" / "episodes.sqlite") == 0 and time.time() < deadline:
        time.sleep(0.2)  # workers are running episodes
    assert run.poll() is None
    os.kill(run.pid, signal.SIGKILL)
    run.wait(timeout=60)
    deadline = time.time() + 15
    while _group_alive(run.pid) and time.time() < deadline:
        time.sleep(0.2)
    alive = _group_alive(run.pid)
    if alive:
        os.killpg(run.pid, signal.SIGKILL)
    assert not alive, "the workers outlived the killed main process"


def _units(db_path) -> set:
    db = sqlite3.connect(db_path)
    try:
        return {row[0] for row in db.execute("SELECT unit_id FROM episodes")}
    finally:
        db.close()


@pytest.mark.slow
def test_ctrl_c_stops_cleanly_and_resumes(write_suite, tmp_path):
    # a policy that waits while a hold file exists: when Ctrl-C comes, the run is surely
    # still going (its units cannot finish), while the other policies' episodes get stored
    hold = tmp_path / "hold"
    hold.write_text("")
    (tmp_path / "slow_policy.py").write_text(
        "import os, time\n"
        "from harness import registry\n"
        "from heuristics.random_policy import RandomPolicy\n"
        f"HOLD = {str(hold)!r}\n"
        "class Slow(RandomPolicy):\n"
        "    def act(self, obs, world=None):\n"
        "        while os.path.exists(HOLD):\n"
        "            time.sleep(0.02)\n"
        "        return super().act(obs)\n"
        "registry.register('policy', 'slow', 'slow_policy:Slow', 'a random policy that waits for a file')\n")
    suite = write_suite(FAULT_SUITE.replace("  - id: random\n", "") + "  - id: slow\nplugins: [slow_policy]\n")
    run = start(suite, tmp_path / "r", tmp_path / "cache", extra_path=tmp_path)
    db = tmp_path / "r" / "tiny" / "episodes.sqlite"
    deadline = time.monotonic() + 180
    while run.poll() is None and time.monotonic() < deadline:  # interrupt once episodes are being stored
        if db.exists() and _stored(db) > 0:
            break
        time.sleep(0.02)
    assert run.poll() is None, "the run ended while its slow policy was held"
    os.killpg(run.pid, signal.SIGINT)
    out, err = run.communicate(timeout=60)
    text = err.decode()
    assert run.returncode == 130, text
    assert "Traceback" not in text
    assert "interrupted" in text
    stored = integrity(db)
    kept = _units(db)
    assert 0 < stored == len(kept)
    hold.unlink()
    again = start(suite, tmp_path / "r", tmp_path / "cache", extra_path=tmp_path)
    assert again.wait(timeout=300) == 0
    assert kept < _units(db)  # nothing finished before Ctrl-C was lost, and the rest ran
    assert integrity(db) == len(_units(db))
