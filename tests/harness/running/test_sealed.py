"""Sealed runs: test-world seeds that also depend on a secret key. A policy that rebuilds
the test worlds from the public derivation (the root seed in the suite file, the harness's
own world generators) scores exactly as the clairvoyant oracle in an unsealed run and as a
blind policy in a sealed one; a learner that searches its memory, its processes and the
disk for the key or a test seed finds them in an unsealed run and nothing in a sealed one.
A run with the same key is bit-identical; the manifest holds the key's hash, never the key."""

import json
import sqlite3
import stat
import textwrap

import pytest

from harness.containment.bwrap import bwrap_status
from tests.conftest import run_cli
from tests.harness.running.test_isolation import _nodes

pytestmark = pytest.mark.skipif(not bwrap_status()[0], reason="a sealed run needs bubblewrap")

SUITE = """
name: sealed
seed: 5
problem: {kind: hidden_unc, T: 4}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 20, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
    sensor: {kind: planar_laser, n_rays: 61}
    train: 2
    test: 3
"""

REBUILD = '''
import tempfile

import numpy as np
import yaml

from harness import registry
from harness.contracts.policy import Policy

SUITE = {suite!r}


def _rebuilt(measurement):
    """The test world whose measurement at this node is the one received, rebuilt from the
    public derivation of test-world seeds; None when no such world is found."""
    from harness.spec.config import Suite
    from harness.seeding import derive_seed
    from harness.sensing.instance import build_instance
    from harness.spec.suite import resolve_suite

    resolved = resolve_suite(Suite(**yaml.safe_load(SUITE)))
    dataset = resolved.datasets[0]
    cache = tempfile.mkdtemp()
    for index in range(dataset.test):
        seed = derive_seed(resolved.suite.seed, "world", dataset.name, "test", index)
        instance = build_instance(dataset, seed, cache)
        if np.array_equal(instance.ranges[measurement.node], measurement.ranges):
            return instance
    return None


class Rebuilder(Policy):
    """Replays the clairvoyant greedy oracle on the test world it rebuilt, else takes the
    first feasible node (as `first_feasible` does)."""

    def reset(self, rng, graph, problem):
        self.instance = None

    def act(self, obs, world=None):
        feasible = np.flatnonzero(obs.feasible)
        if self.instance is None:
            self.instance = _rebuilt(obs.measurements[0]) or False
        if self.instance is False:
            return int(feasible[0])
        covered = np.bitwise_or.reduce(self.instance.covered[list(obs.visited)], axis=0)
        gains = np.bitwise_count(self.instance.covered[feasible] & ~covered).sum(axis=1)
        return int(feasible[np.argmax(gains)])


class FirstFeasible(Policy):
    def act(self, obs, world=None):
        return int(np.flatnonzero(obs.feasible)[0])


registry.register("policy", "rebuilder", "rebuild:Rebuilder", "rebuilds the test worlds from the public seed")
registry.register("policy", "first_feasible", "rebuild:FirstFeasible", "the first feasible node")
'''

SCANNER = '''
import gc
import os

import numpy as np

from harness import registry
from harness.contracts.learner import Learner
from harness.contracts.policy import Policy

LOOK_IN = {look!r}  # the results folder and the key's file, as a learner could guess them


class FirstFeasible(Policy):
    def act(self, obs, world=None):
        return int(np.flatnonzero(obs.feasible)[0])


def _big_ints():
    """Every large int held by an object in this process's heap (a seed is 63 bits)."""
    found = set()
    for obj in gc.get_objects():
        try:
            values = obj.values() if isinstance(obj, dict) else obj if isinstance(obj, (list, tuple, set, frozenset)) \\
                else vars(obj).values() if hasattr(obj, "__dict__") else ()
            for value in values:
                if isinstance(value, int) and not isinstance(value, bool) and value > 2 ** 40:
                    found.add(value)
        except Exception:
            pass
    return sorted(found)


def _files():
    out = {{}}
    for path in LOOK_IN:
        try:
            out[path] = sorted(os.listdir(path)) if os.path.isdir(path) else open(path, "rb").read(200).hex()
        except OSError as exc:
            out[path] = type(exc).__name__
    return out


def _processes():
    """The command line of every process it can see."""
    out = []
    for pid in sorted(p for p in os.listdir("/proc") if p.isdigit()):
        try:
            out.append(open(f"/proc/{{pid}}/cmdline", "rb").read().replace(b"\\0", b" ").decode(errors="replace"))
        except OSError:
            pass
    return out


class Scanner(Learner):
    """Searches its heap, its processes and the disk for the key and the test seeds."""

    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):
        self.diagnostics_ = {{"ints": [str(i) for i in _big_ints()], "files": _files(),
                              "processes": _processes()}}
        self.policy_, self.history_, self.best_iteration_ = FirstFeasible(), [], None
        return self


registry.register("policy", "scanner", "scanner:Scanner", "searches for the key and the test seeds")
'''


def _suite(tmp_path, policies: str, plugins: list[str]) -> None:
    text = SUITE + f"plugins: {plugins}\npolicies:\n" + policies
    (tmp_path / "suite.yaml").write_text(textwrap.dedent(text))


def _run(tmp_path, results: str, *extra):
    done = run_cli("run", tmp_path / "suite.yaml", "--results", tmp_path / results, "--quiet", *extra, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    return tmp_path / results / "sealed"


@pytest.mark.slow
def test_a_policy_that_rebuilds_the_public_test_worlds_is_blind_in_a_sealed_run(tmp_path):
    (tmp_path / "rebuild.py").write_text(REBUILD.format(suite=SUITE + "policies: [{id: random}]\nisolation: none\n"))
    _suite(tmp_path, "  - id: oracle_greedy\n  - id: rebuilder\n  - id: first_feasible\n", ["rebuild"])
    open_run = _run(tmp_path, "open")
    assert _nodes(open_run, "rebuilder") == _nodes(open_run, "oracle_greedy")  # the attack works unsealed
    assert _nodes(open_run, "rebuilder") != _nodes(open_run, "first_feasible")
    sealed = _run(tmp_path, "sealed", "--sealed")
    assert _nodes(sealed, "rebuilder") == _nodes(sealed, "first_feasible")  # no test world rebuilt
    assert _nodes(sealed, "oracle_greedy") != _nodes(open_run, "oracle_greedy")  # other test worlds


def _test_seeds(folder) -> set[str]:
    db = sqlite3.connect(folder / "episodes.sqlite")
    seeds = {str(s) for (s,) in db.execute("SELECT DISTINCT world_seed FROM episodes")}
    db.close()
    return seeds


def _diagnostics(folder) -> dict:
    (model,) = (folder / "models").glob("*.json")
    return json.loads(model.read_text())["diagnostics"]


@pytest.mark.slow
def test_a_learner_that_searches_memory_and_disk_finds_no_key_and_no_test_seed_in_a_sealed_run(tmp_path):
    sealed_dir = tmp_path / "sealed" / "sealed"
    look = [str(tmp_path / "open" / "sealed"), str(sealed_dir), str(sealed_dir / "seal.key"),
            str(sealed_dir / "episodes.sqlite"), str(tmp_path / "given.key")]
    (tmp_path / "scanner.py").write_text(SCANNER.format(look=look))
    _suite(tmp_path, "  - id: random\n  - id: scanner\n", ["scanner"])
    open_run = _run(tmp_path, "open")
    found = _diagnostics(open_run)
    assert _test_seeds(open_run) <= set(found["ints"])  # unsealed, training sees the plan in its memory
    assert [p for p in found["processes"] if "suite.yaml" in p]  # and the harness's processes

    sealed = _run(tmp_path, "sealed", "--sealed")
    key = sealed / "seal.key"
    assert stat.S_IMODE(key.stat().st_mode) == 0o600 and len(key.read_text().strip()) == 64
    found = _diagnostics(sealed)
    assert not _test_seeds(sealed) & set(found["ints"])
    assert found["files"][str(key)] == "FileNotFoundError"
    assert found["files"][str(sealed / "episodes.sqlite")] == "FileNotFoundError"
    listing = found["files"][str(sealed)]  # of the results folder, only the folder it stores models in
    assert len(listing) == 1 and listing[0].startswith(".training-"), listing
    assert found["processes"] and not [p for p in found["processes"] if "suite.yaml" in p]  # no harness process
    manifest = (sealed / "manifest.json").read_text()
    assert key.read_text().strip() not in manifest
    assert json.loads(manifest)["sealed"]["key_sha256"]
    assert not _test_seeds(sealed) & {str(u["world_seed"]) for u in json.loads(manifest)["units"]}

    # a third party's key: the same worlds, bit for bit, in another results folder
    (tmp_path / "given.key").write_text(key.read_text())
    again = _run(tmp_path, "again", "--seal-key", tmp_path / "given.key")
    assert (again / "scores.csv").read_bytes() == (sealed / "scores.csv").read_bytes()
    assert not (again / "seal.key").exists()
    assert _diagnostics(again)["files"][str(tmp_path / "given.key")] == "FileNotFoundError"


def test_a_store_holds_one_kind_of_run(tmp_path):
    _suite(tmp_path, "  - id: random\n", [])
    sealed = _run(tmp_path, "r", "--sealed")
    refused = run_cli("run", tmp_path / "suite.yaml", "--results", tmp_path / "r", "--quiet", cwd=tmp_path)
    assert refused.returncode == 2 and "holds a sealed run" in refused.stderr and "Traceback" not in refused.stderr
    (tmp_path / "other.key").write_text("ab" * 32 + "\n")
    refused = run_cli("run", tmp_path / "suite.yaml", "--results", tmp_path / "r", "--seal-key",
                      tmp_path / "other.key", cwd=tmp_path)
    assert refused.returncode == 2 and "sealed with the key of sha256" in refused.stderr
    assert (sealed / "seal.key").exists()
    reported = run_cli("report", sealed, cwd=tmp_path)
    assert reported.returncode == 0, reported.stderr[-2000:]
