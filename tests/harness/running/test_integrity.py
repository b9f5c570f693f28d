"""Damage heals and never changes a number: corrupted or foreign cache entries and stored
models are reported in one line and rebuilt; two first runs at once share one store; a
full disk, a damaged store and a store of another version are one-line errors (exit 2);
a partial store is reported as such."""

import json
import multiprocessing
import shutil
import sqlite3
import subprocess
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.errors import StoreError
from harness.running.store import Store
from tests.conftest import TINY_SUITE

LEARNER_SUITE = TINY_SUITE.replace("    test: 2\n", "    train: 1\n    test: 2\n").replace("  - id: oracle_greedy\n",
                                   "  - id: oracle_greedy\n  - id: reward_agg\n"
                                   "    params: {iterations: 1, rollins: 12, regressor_params: {n_estimators: 5}}\n")


def _run(suite, results, capsys, cache=None):
    args = ["run", str(suite), "--results", str(results), "--workers", "1", "--quiet"]
    code = main(args + (["--cache", str(cache)] if cache else []))
    return code, capsys.readouterr()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reference")
    suite = folder / "suite.yaml"
    suite.write_text(TINY_SUITE)
    assert main(["run", str(suite), "--results", str(folder / "r"), "--workers", "1", "--quiet"]) == 0
    return suite, (folder / "r" / "tiny" / "table.csv").read_bytes(), folder / "r" / ".cache" / "instances"


def _damage(entry: Path, how: str) -> None:
    if how == "random bytes in covered.npy":
        path = entry / "covered.npy"
        data = bytearray(path.read_bytes())
        header = 128
        data[header:] = np.random.default_rng(0).integers(0, 256, len(data) - header, dtype=np.uint8).tobytes()
        path.write_bytes(bytes(data))
    elif how == "0-byte ranges.npy":
        (entry / "ranges.npy").write_bytes(b"")
    elif how == "meta.json of null":
        (entry / "meta.json").write_text("null")
    elif how == "meta.json of another version":
        meta = json.loads((entry / "meta.json").read_text())
        (entry / "meta.json").write_text(json.dumps(dict(meta, version=1)))


@pytest.mark.parametrize("how", ["random bytes in covered.npy", "0-byte ranges.npy", "meta.json of null",
                                 "meta.json of another version"])
def test_a_damaged_cache_entry_is_rebuilt_and_the_table_is_unchanged(reference, how, tmp_path, capsys):
    suite, table, cache = reference
    mine = tmp_path / "cache"
    shutil.copytree(cache, mine)
    entries = sorted(p for p in mine.iterdir() if p.is_dir())
    for entry in entries:
        _damage(entry, how)
    code, out = _run(suite, tmp_path / "r", capsys, mine)
    assert code == 0, out.err
    assert (tmp_path / "r" / "tiny" / "table.csv").read_bytes() == table
    assert "damaged cache entry" in out.err and "Traceback" not in out.err
    # healed: a second run reads the cache without a notice
    shutil.rmtree(tmp_path / "r")
    code, out = _run(suite, tmp_path / "r", capsys, mine)
    assert code == 0 and "damaged" not in out.err


def test_a_truncated_model_is_trained_again(tmp_path, capsys):
    suite = tmp_path / "suite.yaml"
    suite.write_text(LEARNER_SUITE)
    code, _ = _run(suite, tmp_path / "r", capsys)
    assert code == 0
    models = sorted((tmp_path / "r" / "tiny" / "models").glob("*.joblib"))
    table = (tmp_path / "r" / "tiny" / "table.csv").read_bytes()
    for model in models:
        model.write_bytes(model.read_bytes()[:100])
    db = sqlite3.connect(tmp_path / "r" / "tiny" / "episodes.sqlite")
    db.execute("DELETE FROM episodes WHERE policy = 'reward_agg'")
    db.commit()
    db.close()
    code, out = _run(suite, tmp_path / "r", capsys)
    assert code == 0, out.err
    assert "damaged stored model" in out.err
    assert (tmp_path / "r" / "tiny" / "table.csv").read_bytes() == table


def _open_store(folder, barrier, errors):
    try:
        barrier.wait(timeout=30)
        Store(Path(folder), "race").close()
    except Exception as exc:  # reported to the parent
        errors.put(f"{type(exc).__name__}: {exc}")


def test_two_first_runs_at_once_share_one_store(tmp_path):
    context = multiprocessing.get_context("fork")
    for trial in range(20):
        folder = tmp_path / f"t{trial}"
        barrier, errors = context.Barrier(2), context.Queue()
        workers = [context.Process(target=_open_store, args=(folder, barrier, errors)) for _ in range(2)]
        for w in workers:
            w.start()
        for w in workers:
            w.join(timeout=60)
        assert errors.empty(), errors.get()
        store = Store(folder, "race")
        assert store.get_meta("suite") == "race"
        store.close()


def test_garbage_pages_in_the_store_are_one_line(reference, tmp_path, capsys):
    suite, _, cache = reference
    code, _ = _run(suite, tmp_path / "r", capsys, cache)
    path = tmp_path / "r" / "tiny" / "episodes.sqlite"
    data = bytearray(path.read_bytes())
    data[4096:] = np.random.default_rng(1).integers(0, 256, len(data) - 4096, dtype=np.uint8).tobytes()
    path.write_bytes(bytes(data))
    for suffix in ("-wal", "-shm"):
        Path(str(path) + suffix).unlink(missing_ok=True)
    code, out = _run(suite, tmp_path / "r", capsys, cache)
    assert code == 2 and len(out.err.strip().splitlines()) == 1, out.err
    assert "episodes.sqlite" in out.err


def test_report_of_a_store_from_another_version_is_one_line(reference, tmp_path, capsys):
    suite, _, cache = reference
    _run(suite, tmp_path / "r", capsys, cache)
    store = Store(tmp_path / "r" / "tiny", "tiny")
    stored = json.loads(store.get_meta("resolved_suite"))
    stored["suite"]["a_key_from_the_future"] = 1
    store.set_meta("resolved_suite", json.dumps(stored))
    store.close()
    code = main(["report", str(tmp_path / "r" / "tiny")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "not readable by this version" in err


def test_a_partial_store_is_reported(reference, tmp_path, capsys):
    suite, _, cache = reference
    _run(suite, tmp_path / "r", capsys, cache)
    db = sqlite3.connect(tmp_path / "r" / "tiny" / "episodes.sqlite")
    db.execute("DELETE FROM episodes WHERE unit_id IN (SELECT unit_id FROM episodes WHERE policy = 'random' "
               "AND dataset = 'lines' LIMIT 2)")
    db.commit()
    db.close()
    code = main(["report", str(tmp_path / "r" / "tiny")])
    out = capsys.readouterr()
    assert code == 0
    assert "warning: the store holds fewer episodes than the suite plans; incomplete: lines/random (1/3)" in out.err
    assert "(1/3)" in (tmp_path / "r" / "tiny" / "table.md").read_text()


@pytest.fixture
def small_disk(tmp_path):
    mount = tmp_path / "disk"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mount)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({done.stderr.decode().strip()[:80]})")
    yield mount
    subprocess.run(["umount", "-l", str(mount)], capture_output=True)


def test_a_full_disk_is_one_line_and_the_store_resumes(reference, small_disk, tmp_path, capsys):
    suite, table, cache = reference
    filler = small_disk / "filler"
    free = shutil.disk_usage(small_disk).free
    filler.write_bytes(b"\0" * (free - 96 * 1024))  # room for the store, not for the rendered worlds
    code, out = _run(suite, small_disk / "r", capsys, small_disk / "cache")
    assert code == 2 and len(out.err.strip().splitlines()) == 1, out.err
    assert "cannot write" in out.err and str(small_disk) in out.err and "Traceback" not in out.err
    # the store left behind is usable: with room again the run resumes to the same table
    filler.unlink()
    code, out = _run(suite, small_disk / "r", capsys, small_disk / "cache")
    assert code == 0, out.err
    assert (small_disk / "r" / "tiny" / "table.csv").read_bytes() == table


def test_a_store_on_a_full_disk_is_one_line_and_resumes(reference, small_disk, tmp_path, capsys):
    suite, table, cache = reference
    filler = small_disk / "filler"
    filler.write_bytes(b"\0" * (shutil.disk_usage(small_disk).free - 24 * 1024))  # the store fills up
    code, out = _run(suite, small_disk / "r", capsys, cache)
    assert code == 2 and len(out.err.strip().splitlines()) == 1, out.err
    assert "episodes.sqlite" in out.err and "full" in out.err and "Traceback" not in out.err
    filler.unlink()
    code, out = _run(suite, small_disk / "r", capsys, cache)
    assert code == 0, out.err
    assert (small_disk / "r" / "tiny" / "table.csv").read_bytes() == table


VANISHING = '''
import shutil

from harness import registry
from harness.contracts.policy import Policy


class RemovesTheResults(Policy):
    def act(self, obs, world=None):
        shutil.rmtree(RESULTS, ignore_errors=True)
        return int(obs.feasible.nonzero()[0][0])


registry.register("policy", "removes_results", "vanishing:RemovesTheResults", "deletes the results folder")
'''


def test_a_store_deleted_mid_run_is_an_error_not_a_table(tmp_path, capsys):
    results = tmp_path / "r"
    (tmp_path / "vanishing.py").write_text(VANISHING.replace("RESULTS", repr(str(results / "tiny"))))
    suite = tmp_path / "suite.yaml"
    suite.write_text(TINY_SUITE.replace("  - id: oracle_greedy\n", "  - id: oracle_greedy\n  - id: removes_results\n")
                     + "plugins: [vanishing]\nisolation: none\n")
    code, out = _run(suite, results, capsys)
    assert code == 2, out
    assert "deleted or replaced" in out.err and len(out.err.strip().splitlines()) == 1
    assert not (results / "tiny" / "table.csv").exists()


def test_the_store_notices_its_file_replaced(tmp_path):
    store = Store(tmp_path / "s", "x")
    store.check_present()
    (tmp_path / "s" / "episodes.sqlite").rename(tmp_path / "elsewhere.sqlite")
    with pytest.raises(StoreError, match="deleted or replaced"):
        store.rows()
    store.close()
