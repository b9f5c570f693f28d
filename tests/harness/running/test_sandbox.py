"""A policy's failure stays its own: one that hangs past its time limit, ends its process,
raises KeyboardInterrupt or an OSError or calls sys.exit fails its own units, named by dataset, policy and
world, on one line each; one that writes raw bytes onto its standard output breaks nothing;
every other episode is stored exactly as in a run without them, and the run ends with
exit 1 (not 0, 3 or 130)."""

import sqlite3
import textwrap
import time

import pytest

from tests.conftest import TINY_SUITE, run_cli

BROKEN = '''
import os
import sys
import time

from harness import registry
from harness.contracts.policy import Policy


class _Broken(Policy):
    def act(self, obs, world=None):
        self.fail()
        return int(obs.feasible.nonzero()[0][0])


class Sleeps(_Broken):
    def fail(self):
        time.sleep(600)


class Exits(_Broken):
    def fail(self):
        os._exit(3)


class RawBytes(_Broken):
    def fail(self):
        os.write(1, b"\\x00\\xff not a reply " * 100)


class Interrupts(_Broken):
    def fail(self):
        raise KeyboardInterrupt


class SysExit(_Broken):
    def fail(self):
        sys.exit(0)


class Shouts(_Broken):
    def fail(self):
        raise ValueError("line one\\nline two\\n" + "x" * 2000)


class Misses(_Broken):
    def fail(self):
        open("/no/such/file")


for name, cls in [("sleeps", Sleeps), ("exits", Exits), ("raw_bytes", RawBytes), ("interrupts", Interrupts),
                  ("sys_exit", SysExit), ("shouts", Shouts), ("misses", Misses)]:
    registry.register("policy", name, f"broken:{cls.__name__}", "fails")
'''

LINES_ONLY = TINY_SUITE[:TINY_SUITE.index("  - name: desk")] + "policies:\n  - id: random\n  - id: rear_side_voxel\n"


def _rows(folder, policy):
    db = sqlite3.connect(folder / "episodes.sqlite")
    rows = db.execute("SELECT world_index, nodes, cumulative FROM episodes WHERE policy = ? ORDER BY world_index",
                      (policy,)).fetchall()
    db.close()
    return rows


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reference")
    (folder / "suite.yaml").write_text(LINES_ONLY)
    done = run_cli("run", "suite.yaml", "--results", folder / "r", "--workers", "1", "--quiet", cwd=folder)
    assert done.returncode == 0, done.stderr
    return {p: _rows(folder / "r" / "tiny", p) for p in ("random", "rear_side_voxel")}


BROKEN_IDS = ["exits", "interrupts", "sys_exit", "shouts", "misses"]


@pytest.mark.parametrize("isolation", ["process", "none"])
def test_a_crashing_policy_takes_no_honest_episode_with_it(isolation, reference, tmp_path):
    (tmp_path / "broken.py").write_text(textwrap.dedent(BROKEN))
    broken = [b for b in BROKEN_IDS if isolation == "process" or b != "exits"]  # os._exit in-process ends the worker
    policies = "".join(f"  - id: {b}\n" for b in broken) + "  - id: raw_bytes\n"
    suite = LINES_ONLY.replace("  - id: random\n", "  - id: random\n" + policies, 1)
    (tmp_path / "suite.yaml").write_text(suite + f"plugins: [broken]\nisolation: {isolation}\n")
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "2", "--quiet", cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    failed = [line for line in done.stderr.splitlines() if line.startswith("  ")]
    assert len(failed) == 3 * len(broken), done.stderr  # every broken unit, each on one line
    for line in failed:
        assert line.startswith("  lines/") and " on test world " in line and len(line) < 450, line
        assert any(f"lines/{b} " in line for b in broken), line
    assert any("KeyboardInterrupt" in line for line in failed) and any("SystemExit" in line for line in failed)
    # an OSError the policy raises is its failure at that step, not its process's end
    assert all("FileNotFoundError" in line and "ended" not in line for line in failed if "lines/misses " in line)
    for policy in ("random", "rear_side_voxel"):
        assert _rows(tmp_path / "r" / "tiny", policy) == reference[policy]
    assert len(_rows(tmp_path / "r" / "tiny", "raw_bytes")) == 3


@pytest.mark.slow
def test_a_policy_past_its_time_limit_fails_its_units_and_the_run_goes_on(reference, tmp_path):
    (tmp_path / "broken.py").write_text(textwrap.dedent(BROKEN))
    suite = LINES_ONLY.replace("  - id: random\n", "  - id: random\n  - id: sleeps\n", 1)
    # 4 s: well above a loaded machine's first step of a fresh policy process (1.5 s was not)
    (tmp_path / "suite.yaml").write_text(suite + "plugins: [broken]\nlimits: {step_seconds: 4}\n")
    started = time.monotonic()
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "2", "--quiet", cwd=tmp_path)
    assert time.monotonic() - started < 120
    assert done.returncode == 1, done.stderr
    failed = [line for line in done.stderr.splitlines() if line.startswith("  ")]
    assert len(failed) == 3 and all("lines/sleeps" in f and "time limit (4 s)" in f for f in failed), failed
    assert _rows(tmp_path / "r" / "tiny", "random") == reference["random"]


def test_the_episode_time_limit_counts_every_step(tmp_path):
    slow = BROKEN.replace("time.sleep(600)", "time.sleep(0.6)")
    (tmp_path / "broken.py").write_text(textwrap.dedent(slow))
    suite = LINES_ONLY.replace("  - id: random\n", "  - id: sleeps\n", 1)
    (tmp_path / "suite.yaml").write_text(suite + "plugins: [broken]\nlimits: {step_seconds: 5, episode_seconds: 1.5}\n")
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "2", "--quiet", cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    failed = [line for line in done.stderr.splitlines() if line.startswith("  lines/sleeps")]
    assert len(failed) == 3 and all("episode's time limit, 1.5 s" in line for line in failed), done.stderr


def test_a_policy_that_ends_its_worker_in_process_aborts_the_run_in_one_line(tmp_path):
    (tmp_path / "broken.py").write_text(textwrap.dedent(BROKEN))
    suite = LINES_ONLY.replace("  - id: random\n", "  - id: random\n  - id: exits\n", 1)
    (tmp_path / "suite.yaml").write_text(suite + "plugins: [broken]\nisolation: none\n")
    done = run_cli("run", "suite.yaml", "--results", tmp_path / "r", "--workers", "2", "--quiet", cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert done.stderr.strip().splitlines()[-1].startswith("error: a worker process ended abruptly"), done.stderr
    assert "Traceback" not in done.stderr
