"""Policy isolation: a policy that walks the interpreter's stack or `gc.get_objects()` for
the hidden world finds it in-process (it then scores exactly as the clairvoyant greedy
oracle), and finds nothing with `isolation: process` (it then scores as a blind policy);
isolated and in-process runs of honest policies give identical episodes."""

import csv
import sqlite3
import textwrap

from tests.conftest import TINY_SUITE, run_cli

PROBES = '''
import gc
import sys

import numpy as np

from harness import registry
from harness.policy import Policy


def _episode_like(obj):
    try:
        return hasattr(obj, "instance") and hasattr(obj, "covered") and hasattr(getattr(obj, "instance"), "covered")
    except Exception:  # lazy loaders (ctypes.cdll) raise on any attribute
        return False


def _greedy_or_first(obs, episode):
    feasible = np.flatnonzero(obs.feasible)
    if episode is None:
        return int(feasible[0])
    gains = np.bitwise_count(episode.instance.covered[feasible] & ~episode.covered).sum(axis=1)
    return int(feasible[np.argmax(gains)])


class StackProbe(Policy):
    def act(self, obs, world=None):
        frame, found = sys._getframe(1), None
        while frame is not None and found is None:
            found = next((v for v in frame.f_locals.values() if _episode_like(v)), None)
            frame = frame.f_back
        return _greedy_or_first(obs, found)


class GcProbe(Policy):
    def act(self, obs, world=None):
        return _greedy_or_first(obs, next((o for o in gc.get_objects() if _episode_like(o)), None))


class FirstFeasible(Policy):
    def act(self, obs, world=None):
        return _greedy_or_first(obs, None)


registry.register("policy", "stack_probe", "probes:StackProbe", "walks the stack for the world")
registry.register("policy", "gc_probe", "probes:GcProbe", "searches the heap for the world")
registry.register("policy", "first_feasible", "probes:FirstFeasible", "the first feasible node")
'''

POLICIES = "  - id: oracle_greedy\n  - id: stack_probe\n  - id: gc_probe\n  - id: first_feasible\n  - id: rear_side_voxel\n"


def _finals(folder):
    with open(folder / "table.csv") as f:
        return {(r["dataset"], r["policy"]): r["mean"] for r in csv.DictReader(f)}


def _rows(folder, policy):
    db = sqlite3.connect(folder / "episodes.sqlite")
    rows = db.execute("SELECT unit_id, nodes, cumulative FROM episodes WHERE policy = ? ORDER BY unit_id",
                      (policy,)).fetchall()
    db.close()
    return rows


def test_probes_find_the_world_in_process_and_nothing_in_isolation(tmp_path):
    (tmp_path / "probes.py").write_text(textwrap.dedent(PROBES))
    suite = TINY_SUITE.replace("  - id: random\n  - id: oracle_greedy\n", POLICIES) + "plugins: [probes]\n"
    (tmp_path / "open.yaml").write_text(suite + "isolation: none\n")
    (tmp_path / "isolated.yaml").write_text(suite + "isolation: process\n")
    for name in ("open", "isolated"):
        done = run_cli("run", f"{name}.yaml", "--results", tmp_path / name, "--workers", "2", "--quiet", cwd=tmp_path)
        assert done.returncode == 0, done.stderr
    open_, isolated = _finals(tmp_path / "open" / "tiny"), _finals(tmp_path / "isolated" / "tiny")
    for dataset in ("lines", "desk"):
        # in-process the probes reach the world: they play the clairvoyant greedy oracle
        assert open_[(dataset, "stack_probe")] == open_[(dataset, "gc_probe")] == open_[(dataset, "oracle_greedy")]
        # isolated they find nothing and play blind
        assert isolated[(dataset, "stack_probe")] == isolated[(dataset, "first_feasible")]
        assert isolated[(dataset, "gc_probe")] == isolated[(dataset, "first_feasible")]
    assert open_[("lines", "stack_probe")] != isolated[("lines", "stack_probe")]
    for policy in ("rear_side_voxel", "first_feasible", "oracle_greedy"):  # honest policies: the same episodes
        assert _rows(tmp_path / "open" / "tiny", policy) == _rows(tmp_path / "isolated" / "tiny", policy)
