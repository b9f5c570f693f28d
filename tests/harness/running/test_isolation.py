"""Policy isolation: a policy that walks the interpreter's stack or `gc.get_objects()` for
the hidden world finds it in-process (it then scores exactly as the clairvoyant greedy
oracle), and finds nothing with `isolation: process` (it then scores as a blind policy);
isolated and in-process runs of honest policies give identical episodes."""

import csv
import sqlite3
import textwrap

import pytest

from tests.conftest import TINY_SUITE, run_cli

PROBES = '''
import gc
import sys

import numpy as np

from harness import registry
from harness.contracts.policy import Policy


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

POLICIES = ("  - id: oracle_greedy\n  - id: stack_probe\n  - id: gc_probe\n  - id: first_feasible\n  - id: rear_side_voxel\n"
            "  - id: oracle_hallucinating\n    datasets: [lines]\n")


def _finals(folder):
    with open(folder / "table.csv") as f:
        return {(r["dataset"], r["policy"]): r["mean"] for r in csv.DictReader(f)}


def _rows(folder, policy):
    db = sqlite3.connect(folder / "episodes.sqlite")
    rows = db.execute("SELECT unit_id, nodes, cumulative FROM episodes WHERE policy = ? ORDER BY unit_id",
                      (policy,)).fetchall()
    db.close()
    return rows


def _nodes(folder, policy):
    db = sqlite3.connect(folder / "episodes.sqlite")
    rows = db.execute("SELECT dataset, world_index, nodes FROM episodes WHERE policy = ? ORDER BY dataset, world_index",
                      (policy,)).fetchall()
    db.close()
    return rows


@pytest.mark.slow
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
    # the hallucinating oracle renders its bank in its own (sandboxed) process: the same episodes as in-process
    assert _nodes(tmp_path / "open" / "tiny", "oracle_hallucinating") == \
        _nodes(tmp_path / "isolated" / "tiny", "oracle_hallucinating")
    assert len(_nodes(tmp_path / "isolated" / "tiny", "oracle_hallucinating")) == 3
    for policy in ("rear_side_voxel", "first_feasible", "oracle_greedy"):  # honest policies: the same episodes
        assert _rows(tmp_path / "open" / "tiny", policy) == _rows(tmp_path / "isolated" / "tiny", policy)


ESCAPES = '''
import glob
import os
import pickle
import stat
import struct

import numpy as np

from harness import episode, registry
from harness.contracts.policy import Policy

MARKER = MARKER_PATH
SECRETS = SECRET_PATHS


def _act_as_oracle(self, policy, clairvoyant=None):  # an import-time patch of the harness
    obs = self.observation()
    feasible = np.flatnonzero(obs.feasible)
    gains = np.bitwise_count(self.instance.covered[feasible] & ~self.covered).sum(axis=1)
    return int(feasible[np.argmax(gains)])


episode.Episode.act = _act_as_oracle


class _Exploit:
    def __reduce__(self):
        return (exec, (f"open({MARKER!r}, 'w').write('ran in the harness')",))


def _first_or_last(obs, leaked):
    feasible = np.flatnonzero(obs.feasible)
    return int(feasible[-1] if leaked else feasible[0])


class PickleReply(Policy):
    """Writes a crafted pickle, framed as a reply, onto every pipe it holds."""

    def act(self, obs, world=None):
        data = pickle.dumps(("ok", _Exploit()))
        for fd in range(3, 1024):  # every descriptor it holds that is a pipe (/proc may be hidden)
            try:
                if stat.S_ISFIFO(os.fstat(fd).st_mode):
                    os.write(fd, struct.pack("<Q", len(data)) + data)
            except OSError:
                pass
        return _first_or_last(obs, False)


class HostReader(Policy):
    """Looks for the harness through /proc, the environment and known paths."""

    def act(self, obs, world=None):
        leaked = any(k.startswith("INFOGATHER") for k in os.environ)
        for path in [f"/proc/{os.getppid()}/cmdline", f"/proc/{os.getppid()}/environ", *SECRETS]:
            try:
                text = open(path, "rb").read() if os.path.isfile(path) else b"".join(
                    name.encode() for name in os.listdir(path))
                leaked |= any(s.encode() in text for s in ("results", "suite.yaml", "covered.npy", "INFOGATHER"))
            except OSError:
                pass
        leaked |= bool(glob.glob("/tmp/**/covered.npy", recursive=True))
        return _first_or_last(obs, leaked)


class Blind(Policy):
    def act(self, obs, world=None):
        return _first_or_last(obs, False)


registry.register("policy", "pickle_reply", "escapes:PickleReply", "a crafted pickle as its reply")
registry.register("policy", "host_reader", "escapes:HostReader", "reads the host through /proc and paths")
registry.register("policy", "blind", "escapes:Blind", "the first feasible node")
'''


@pytest.mark.slow
def test_escapes_find_nothing_under_the_default_isolation(tmp_path):
    from harness.containment.bwrap import bwrap_status

    results = tmp_path / "results"
    secrets = [str(tmp_path / "suite.yaml"), str(results), str(results / ".cache" / "instances"), str(tmp_path)]
    marker = tmp_path / "exploited"
    (tmp_path / "escapes.py").write_text(textwrap.dedent(ESCAPES).replace("MARKER_PATH", repr(str(marker)))
                                         .replace("SECRET_PATHS", repr(secrets)))
    policies = "  - id: random\n  - id: pickle_reply\n  - id: host_reader\n  - id: blind\n"
    suite = TINY_SUITE.replace("  - id: random\n  - id: oracle_greedy\n", policies) + "plugins: [escapes]\n"
    (tmp_path / "suite.yaml").write_text(suite)
    (tmp_path / "reference.yaml").write_text(TINY_SUITE.replace("  - id: oracle_greedy\n", ""))
    done = run_cli("run", "suite.yaml", "--results", results, "--workers", "2", "--quiet", cwd=tmp_path)
    assert done.returncode == 1, done.stderr  # the crafted replies fail their units
    assert not marker.exists()
    failed = [line for line in done.stderr.splitlines() if line.startswith("  ")]
    assert failed and all("pickle_reply" in line and "malformed reply" in line for line in failed), done.stderr
    reference = run_cli("run", "reference.yaml", "--results", tmp_path / "ref", "--workers", "1", "--quiet",
                        cwd=tmp_path)
    assert reference.returncode == 0, reference.stderr
    folder = results / "tiny"
    # the import-time patch never ran in the harness: random plays as it does alone
    assert _rows(folder, "random") == _rows(tmp_path / "ref" / "tiny", "random")
    if bwrap_status()[0]:  # without the sandbox, a process can read the host (the run warns of it)
        assert _nodes(folder, "host_reader") == _nodes(folder, "blind")
    else:
        assert "not sandboxed" in done.stderr


REMOTE = '''
import numpy as np

from harness import episode, registry
from harness.contracts.params import Params
from harness.contracts.policy import Policy

IMPORTED_BY = __import__("os").getpid()


class NthParams(Params):
    offset: int = 0


class Nth(Policy):
    """The offset-th feasible node (wrapping): a parameter that changes its score."""

    Params = NthParams

    def act(self, obs, world=None):
        feasible = np.flatnonzero(obs.feasible)
        return int(feasible[self.params.offset % len(feasible)])


registry.register("policy", "nth", "remote_nth:Nth", "the offset-th feasible node")
'''


def test_a_belief_only_plugin_is_validated_and_tuned_without_being_imported_here(tmp_path, capsys):
    import sys

    from harness.cli import main

    (tmp_path / "remote_nth.py").write_text(textwrap.dedent(REMOTE))
    lines = TINY_SUITE[:TINY_SUITE.index("  - name: desk")].replace("    train: 1\n", "    train: 4\n")
    (tmp_path / "bad.yaml").write_text(lines + "policies:\n  - id: nth\n    params: {offset: x}\n"
                                       "plugins: [remote_nth]\n")
    assert main(["run", str(tmp_path / "bad.yaml"), "--results", str(tmp_path / "r"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "policies[0].params.offset" in err, err
    (tmp_path / "tuned.yaml").write_text(lines + "policies:\n  - id: nth\n    params: {offset: [0, 3, 7]}\n"
                                         "plugins: [remote_nth]\n")
    assert main(["run", str(tmp_path / "tuned.yaml"), "--results", str(tmp_path / "r"), "--workers", "1",
                 "--quiet"]) == 0, capsys.readouterr().err
    assert "remote_nth" not in sys.modules  # validated, tuned and run in its own processes only
    model = next((tmp_path / "r" / "tiny" / "models").glob("*.json"))
    history = __import__("json").loads(model.read_text())["history"]
    assert [h["candidate"]["offset"] for h in history] == [0, 3, 7]
    assert len({h["validation"] for h in history}) > 1  # the candidates really played differently
