"""Hostile and wrong input: every suite file in `bad_suites/` fails with a one-line error
naming the place (the `# expect:` line of the file), exit code 2, and writes nothing;
stores of another suite or format, and unusable results folders, are refused without
touching what is stored."""

import os
import sqlite3
from pathlib import Path

import pytest

from harness.cli import main
from harness.running.store import Store

BAD = Path(__file__).parent / "bad_suites"
CASES = sorted(p.name for p in BAD.glob("*.yaml"))


def expected(path: Path) -> str:
    first = path.read_text().splitlines()[0] if path.read_text() else ""
    return first.removeprefix("# expect:").strip()


def test_there_are_cases():
    assert len(CASES) >= 20


@pytest.mark.parametrize("name", CASES)
def test_bad_suite(name, tmp_path, capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(BAD / "plugins"))
    results = tmp_path / "results"
    code = main(["run", str(BAD / name), "--results", str(results), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert err.startswith("error: ") and str(BAD / name) in err
    assert expected(BAD / name) in err, err
    assert not results.exists()


def _run_tiny(tiny_suite, results, capsys):
    code = main(["run", str(tiny_suite), "--results", str(results), "--workers", "1", "--quiet"])
    return code, capsys.readouterr()


def test_results_path_that_is_a_file(tiny_suite, tmp_path, capsys):
    (tmp_path / "file").write_text("not a folder")
    code, out = _run_tiny(tiny_suite, tmp_path / "file" / "results", capsys)
    assert code == 2 and "is not a directory" in out.err
    assert (tmp_path / "file").read_text() == "not a folder"


def test_unwritable_results_folder(tiny_suite, tmp_path, capsys):
    import os

    if os.geteuid() == 0:
        pytest.skip("root can write anywhere: permission bits cannot make a folder unwritable")
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    code, out = _run_tiny(tiny_suite, folder / "results", capsys)
    assert code == 2 and "not writable" in out.err


def test_store_of_another_suite_is_refused_and_untouched(tiny_suite, tmp_path, capsys):
    store = Store(tmp_path / "results" / "tiny", "someone_else")
    store.put({"unit_id": "u1", "dataset": "d", "split": "test", "world_index": 0, "world_seed": 1,
               "instance_key": "k", "policy": "p", "policy_spec": {}, "problem": {}, "episode_seed": 2,
               "nodes": [0], "rewards": [], "cumulative": [0.5], "final_reward": 0.5, "travel": 0.0,
               "steps": 0, "wall_time": 0.1})
    store.close()
    before = (tmp_path / "results" / "tiny" / "episodes.sqlite").read_bytes()
    code, out = _run_tiny(tiny_suite, tmp_path / "results", capsys)
    assert code == 2 and "belongs to suite 'someone_else'" in out.err
    assert len(out.err.strip().splitlines()) == 1
    assert (tmp_path / "results" / "tiny" / "episodes.sqlite").read_bytes() == before
    assert not (tmp_path / "results" / "tiny" / "table.csv").exists()


def test_store_of_an_older_format_is_refused(tiny_suite, tmp_path, capsys):
    folder = tmp_path / "results" / "tiny"
    folder.mkdir(parents=True)
    db = sqlite3.connect(folder / "episodes.sqlite")
    db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
    db.executemany("INSERT INTO meta VALUES (?, ?)", [("format", "0"), ("suite", "tiny")])
    db.commit()
    db.close()
    code, out = _run_tiny(tiny_suite, tmp_path / "results", capsys)
    assert code == 2 and "store format '0'" in out.err


def test_not_a_store(tiny_suite, tmp_path, capsys):
    folder = tmp_path / "results" / "tiny"
    folder.mkdir(parents=True)
    (folder / "episodes.sqlite").write_bytes(b"this is not sqlite at all" * 100)
    code, out = _run_tiny(tiny_suite, tmp_path / "results", capsys)
    assert code == 2 and "not a usable results store" in out.err


def test_report_of_a_folder_without_store(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "no results store" in capsys.readouterr().err


def test_bad_cli_values(tiny_suite, tmp_path, capsys):
    assert main(["run", str(tiny_suite), "--workers", "0", "--results", str(tmp_path / "r")]) == 2
    assert "--workers" in capsys.readouterr().err
    assert main(["preview", "forest", "--params", "{bad json"]) == 2
    assert "--params: not valid JSON" in capsys.readouterr().err
    assert main(["preview", "forest", "--params", '{"density": -1}']) == 2
    assert "preview.params.density" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("value", ["0", "two", "-1", "1025"])
def test_a_bad_default_worker_count_is_refused_before_anything_is_written(value, tiny_suite, tmp_path, capsys,
                                                                          monkeypatch):
    monkeypatch.setenv("INFOGATHER_WORKERS", value)
    assert main(["run", str(tiny_suite), "--results", str(tmp_path / "r"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"INFOGATHER_WORKERS: must be a whole number from 1 to 1024 (got '{value}')" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "r" / "tiny").exists()


def test_the_warmup_refuses_a_bad_default_worker_count_in_one_line():
    import subprocess
    import sys

    from tests.conftest import ROOT

    env = dict(os.environ, INFOGATHER_WORKERS="two", PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-m", "harness.warmup"], env=env, capture_output=True, text=True, cwd=ROOT,
                          timeout=120)
    assert done.returncode == 2 and done.stderr.strip().splitlines() == [
        "error: INFOGATHER_WORKERS: must be a whole number from 1 to 1024 (got 'two')"], done.stderr


def test_a_module_attr_id_that_is_not_a_policy_never_runs(tmp_path, capsys):
    marker = tmp_path / "owned"
    suite = tmp_path / "s.yaml"
    suite.write_text(f"""name: bad
seed: 1
problem: {{kind: hidden_unc, T: 3}}
datasets: [{{name: lines, world: parallel_lines, dimension: 2, test: 1}}]
policies: [{{id: "os:system", params: {{command: "touch {marker}"}}}}]
""")
    code = main(["run", str(suite), "--results", str(tmp_path / "r"), "--quiet"])
    assert code == 2 and "is not a Policy or Learner class" in capsys.readouterr().err
    assert not marker.exists() and not (tmp_path / "r").exists()


@pytest.mark.parametrize("where", ["name", "policy id", "world param"])
def test_errors_cap_what_they_echo(where, tmp_path, capsys):
    long = "x" * 600_000
    text = {"name": f"name: {long}\n", "policy id": "name: ok\n", "world param": "name: ok\n"}[where]
    policy = long if where == "policy id" else "random"
    params = f"{{{long}: 1}}" if where == "world param" else "{}"
    suite = tmp_path / "s.yaml"
    suite.write_text(text + f"""seed: 1
problem: {{kind: hidden_unc, T: 3}}
datasets: [{{name: lines, world: parallel_lines, dimension: 2, params: {params}, test: 1}}]
policies: [{{id: {policy}}}]
""")
    code = main(["run", str(suite), "--results", str(tmp_path / "r"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and len(err) < 1000, err[:300]


@pytest.mark.parametrize("args, expect", [
    (["--seed", "-1"], "--seed: must be a non-negative integer"),
    (["-o", "{file}/x.png"], "is not a directory"),
    (["-o", "{dir}"], "is a directory; give a PNG file path"),
])
def test_preview_bad_arguments(args, expect, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    (tmp_path / "folder").mkdir()
    args = [a.format(file=tmp_path / "file", dir=tmp_path / "folder") for a in args]
    code = main(["preview", "office_desk", *args])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and expect in err, err
    assert (tmp_path / "file").read_text() == "x" and not any((tmp_path / "folder").iterdir())


def test_a_recording_fused_too_finely_is_refused_before_it_is_read(recorded_desk, tmp_path, capsys):
    """The fusion grid of a recorded sequence counts: a voxel size that would fuse its
    surface into tens of GiB is refused in one line, before any frame is fused."""
    import time

    suite = tmp_path / "fine.yaml"
    suite.write_text(f"""
name: fine
seed: 1
problem: {{kind: hidden_unc, T: 3}}
datasets:
  - {{name: desk, world: tum_rgbd, params: {{path: "{recorded_desk}", poses: 20}}, voxel_size: 0.0005, test: 1}}
policies: [{{id: random}}]
""")
    started = time.monotonic()
    code = main(["run", str(suite), "--results", str(tmp_path / "results"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "voxel_size / 3" in err and "fused surface" in err, err
    assert time.monotonic() - started < 20
    assert not (tmp_path / "results").exists()
