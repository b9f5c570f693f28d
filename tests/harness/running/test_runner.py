"""The run pipeline: resume, no re-rendering, byte-identical tables, identical episodes
across worker counts, failures reported per unit."""

import sqlite3

import pytest

from harness import pipeline
from harness.running import planning
from harness.spec.suite import load_suite
from harness.running.store import Store
from tests.conftest import TINY_SUITE, run_cli


def _episode_rows(folder):
    db = sqlite3.connect(folder / "episodes.sqlite")
    rows = db.execute("SELECT unit_id, nodes, rewards, cumulative, final_reward, travel, steps, episode_seed "
                      "FROM episodes ORDER BY unit_id").fetchall()
    db.close()
    return rows


def test_rerun_is_identical_and_does_nothing(tiny_suite, tmp_path):
    resolved = load_suite(tiny_suite)
    first = pipeline.run(resolved, tmp_path / "r", workers=1)
    units = planning.plan(resolved)
    assert first.planned == len(units) == (3 + 2) * 2
    assert first.stored == first.planned and first.rendered == 5 and not first.failures
    table = (tmp_path / "r" / "tiny" / "table.csv").read_bytes()
    second = pipeline.run(resolved, tmp_path / "r", workers=1)
    assert second.skipped == second.planned and second.stored == 0 and second.rendered == 0
    assert (tmp_path / "r" / "tiny" / "table.csv").read_bytes() == table
    for name in ("table.md", "table.tex", "curves_lines.png", "curves_desk.png", "manifest.json"):
        assert (tmp_path / "r" / "tiny" / name).stat().st_size > 0


def test_the_manifest_names_the_revisions_that_ran_the_store(tiny_suite, tmp_path, monkeypatch):
    """The report's git_revision is the checkout writing it; run_revisions the ones that
    ran its episodes, one entry per change of revision, oldest first."""
    import json

    from harness.reporting import manifest

    resolved = load_suite(tiny_suite)
    monkeypatch.setattr(manifest, "git_revision", lambda dirty=False: "aaa" + ("+modified" if dirty else ""))
    pipeline.run(resolved, tmp_path / "r", workers=1)
    store = Store(tmp_path / "r" / "tiny", "tiny")
    db = sqlite3.connect(store.path)
    db.execute("DELETE FROM episodes WHERE rowid IN (SELECT rowid FROM episodes LIMIT 2)")
    db.commit()
    db.close()
    store.close()
    monkeypatch.setattr(manifest, "git_revision", lambda dirty=False: "bbb")
    pipeline.run(resolved, tmp_path / "r", workers=1)  # two episodes run again, at another revision
    pipeline.run(resolved, tmp_path / "r", workers=1)  # nothing runs: no new entry
    written = json.loads((tmp_path / "r" / "tiny" / "manifest.json").read_text())
    assert [r["revision"] for r in written["run_revisions"]] == ["aaa+modified", "bbb"]
    assert written["git_revision"] == "bbb"


def test_worker_counts_give_identical_results(tiny_suite, tmp_path):
    resolved = load_suite(tiny_suite)
    pipeline.run(resolved, tmp_path / "one", workers=1)
    pipeline.run(resolved, tmp_path / "two", cache_dir=tmp_path / "cache2", workers=2)
    assert _episode_rows(tmp_path / "one" / "tiny") == _episode_rows(tmp_path / "two" / "tiny")
    assert (tmp_path / "one" / "tiny" / "table.csv").read_bytes() == (tmp_path / "two" / "tiny" / "table.csv").read_bytes()
    # on two workers each dataset's figures are drawn there: the same files, byte for byte
    figures = sorted(f.name for f in (tmp_path / "one" / "tiny").glob("*.png"))
    assert figures == sorted(f.name for f in (tmp_path / "two" / "tiny").glob("*.png"))
    assert {f"{kind}_{d}.png" for kind in ("curves", "scores", "snapshots") for d in ("lines", "desk")} <= set(figures)
    for name in figures:
        assert (tmp_path / "one" / "tiny" / name).read_bytes() == (tmp_path / "two" / "tiny" / name).read_bytes(), name


def test_seeds_do_not_depend_on_order(write_suite):
    base = load_suite(write_suite(TINY_SUITE))
    swapped_text = TINY_SUITE.replace("  - id: random\n  - id: oracle_greedy\n", "  - id: oracle_greedy\n  - id: random\n")
    swapped = load_suite(write_suite(swapped_text, "swapped.yaml"))
    by_id = lambda units: {u.unit_id: (u.world_seed, u.episode_seed) for u in units}
    assert by_id(planning.plan(base)) == by_id(planning.plan(swapped))


def test_failing_policy_is_reported_and_others_complete(write_suite, tmp_path, monkeypatch):
    (tmp_path / "bad_policy.py").write_text(
        "from harness import registry\n"
        "from harness.contracts.policy import Policy\n"
        "class Boom(Policy):\n"
        "    def act(self, obs, world=None):\n"
        "        raise ValueError('boom at step %d' % obs.t)\n"
        "registry.register('policy', 'boom', 'bad_policy:Boom', 'raises')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    suite = TINY_SUITE.replace("  - id: oracle_greedy\n", "  - id: oracle_greedy\n  - id: boom\n")
    path = write_suite(suite + "plugins: [bad_policy]\n", "with_boom.yaml")
    done = run_cli("run", path, "--results", tmp_path / "r", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 1
    assert "5 unit(s) failed" in done.stderr and "ValueError: boom at step 0" in done.stderr
    rows = _episode_rows(tmp_path / "r" / "tiny")
    assert len(rows) == 10  # random and oracle_greedy on all 5 worlds


def test_store_of_another_suite_is_refused(tmp_path):
    Store(tmp_path / "s", "first").close()
    from harness.errors import StoreError

    with pytest.raises(StoreError, match="belongs to suite 'first'"):
        Store(tmp_path / "s", "second")


def test_cli_run_and_report(tiny_suite, tmp_path):
    done = run_cli("run", tiny_suite, "--results", tmp_path / "r", "--workers", "1", "--quiet")
    assert done.returncode == 0, done.stderr
    assert "oracle_greedy" in done.stdout
    table = (tmp_path / "r" / "tiny" / "table.csv").read_bytes()
    (tmp_path / "r" / "tiny" / "table.csv").unlink()
    again = run_cli("report", tmp_path / "r" / "tiny")
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "r" / "tiny" / "table.csv").read_bytes() == table


@pytest.mark.slow
def test_cli_report_bootstrap_from_the_store_alone(tiny_suite, tmp_path):
    done = run_cli("run", tiny_suite, "--results", tmp_path / "r", "--workers", "1", "--quiet")
    assert done.returncode == 0, done.stderr
    t_table = (tmp_path / "r" / "tiny" / "table.csv").read_text()
    boot = run_cli("report", tmp_path / "r" / "tiny", "--ci", "bootstrap")
    assert boot.returncode == 0, boot.stderr
    boot_table = (tmp_path / "r" / "tiny" / "table.csv").read_text()
    assert boot_table != t_table
    assert run_cli("report", tmp_path / "r" / "tiny", "--ci", "bootstrap").returncode == 0
    assert (tmp_path / "r" / "tiny" / "table.csv").read_text() == boot_table  # seeded
    means = lambda text: [line.split(",")[3] for line in text.splitlines()[1:]]
    assert means(boot_table) == means(t_table)


def test_a_rerun_with_nothing_new_leaves_the_report_alone(tiny_suite, tmp_path):
    resolved = load_suite(tiny_suite)
    pipeline.run(resolved, tmp_path / "r", workers=1)
    folder = tmp_path / "r" / "tiny"
    stamps = {p.name: p.stat().st_mtime_ns for p in folder.iterdir() if p.suffix in (".png", ".csv", ".json")}
    assert "snapshots_desk.png" in stamps and "manifest.json" in stamps
    pipeline.run(resolved, tmp_path / "r", workers=1)
    assert {name: (folder / name).stat().st_mtime_ns for name in stamps} == stamps
    (folder / "curves_lines.png").unlink()  # a missing file is written again
    pipeline.run(resolved, tmp_path / "r", workers=1)
    assert (folder / "curves_lines.png").exists()
    db = sqlite3.connect(folder / "episodes.sqlite")  # a changed store is reported again
    db.execute("DELETE FROM episodes WHERE unit_id = (SELECT MIN(unit_id) FROM episodes)")
    db.commit()
    db.close()
    pipeline.run(resolved, tmp_path / "r", workers=1)
    assert (folder / "table.csv").stat().st_mtime_ns != stamps["table.csv"]


def test_a_relative_results_folder_reaches_isolated_learned_policies(write_suite, tmp_path):
    """The README's own command uses `results/` relative to the working directory; the
    isolated policy processes run elsewhere and must still find the stored models."""
    suite = write_suite(TINY_SUITE + "  - id: reward_agg\n    datasets: [lines]\n"
                        "    params: {iterations: 1, rollins: 2}\nisolation: process\n")
    done = run_cli("run", suite, "--results", "relative_results", "--workers", "1", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rows = Store(tmp_path / "relative_results" / "tiny", "tiny", create=False).rows()
    assert sum(r["policy"] == "reward_agg" for r in rows) == 3


def test_a_run_plans_once(tiny_suite, tmp_path, monkeypatch):
    """The plan is built once per run and handed on: nothing downstream rebuilds it (a
    second planning could disagree with the first about what was run)."""
    calls = []
    make_plan, trainings = planning.make_plan, planning.trainings
    monkeypatch.setattr(pipeline, "make_plan", lambda *a: calls.append("plan") or make_plan(*a))
    monkeypatch.setattr(planning, "trainings", lambda *a, **k: calls.append("trainings") or trainings(*a, **k))
    outcome = pipeline.run(load_suite(tiny_suite), tmp_path / "r", workers=1)
    assert outcome.stored == outcome.planned > 0
    assert calls == ["plan", "trainings"], calls


def test_a_pool_known_broken_aborts_in_one_line_where_a_task_is_submitted():
    """A worker's end breaks the pool: reading the result that lost it, and submitting
    after (where the pool already knows), both abort the run with the same one line."""
    import os

    from harness.errors import RunAborted
    from harness.running.executors import LocalExecutor

    with LocalExecutor(2) as executor:
        with pytest.raises(RunAborted, match="a worker process ended abruptly"):
            list(executor.run(os._exit, [(3,)]))
        with pytest.raises(RunAborted, match="a worker process ended abruptly"):
            list(executor.run(abs, [(-1,), (-2,)]))


OVERLAP_PLUGIN = '''
import os, time
from harness import registry
from harness.contracts.learner import Learner
from harness.contracts.policy import Policy

MARK = os.environ["OVERLAP_MARK"]


class Marker(Policy):
    """Leaves a file behind once it has acted."""

    def act(self, obs, world=None):
        open(MARK, "a").close()
        return int(obs.feasible.nonzero()[0][0])


class First(Policy):
    def act(self, obs, world=None):
        return int(obs.feasible.nonzero()[0][0])


class WaitsForEpisodes(Learner):
    """Trains only once an untrained policy's episode has run."""

    def fit(self, train, problem, oracle=None, belief_spec=None, progress=None):
        deadline = time.monotonic() + 60
        while not os.path.exists(MARK):
            if time.monotonic() > deadline:
                raise TimeoutError("no episode ran while this learner trained")
            time.sleep(0.05)
        self.policy_, self.history_, self.best_iteration_ = First(), [], None
        return self


registry.register("policy", "marker", "overlap_plugin:Marker", "leaves a file")
registry.register("policy", "waits", "overlap_plugin:WaitsForEpisodes", "trains after an episode")
'''


def test_untrained_policies_run_their_episodes_while_learners_train(write_suite, tmp_path, monkeypatch):
    """On several workers the episodes that need no model do not wait for training: a
    learner that trains only once such an episode has run trains (run one stage after
    the other, it would wait for ever), and the run is whole."""
    (tmp_path / "overlap_plugin.py").write_text(OVERLAP_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.setenv("OVERLAP_MARK", str(tmp_path / "an-episode-ran"))
    suite = TINY_SUITE.replace("  - id: random\n  - id: oracle_greedy\n", "  - id: marker\n  - id: waits\n")
    suite = suite.replace("    test: 2\n", "    train: 1\n    test: 2\n")
    path = write_suite(suite + "plugins: [overlap_plugin]\nisolation: none\n", "overlap.yaml")
    outcome = pipeline.run(load_suite(path), tmp_path / "r", workers=2)
    assert not outcome.failures, outcome.failures[0]
    assert outcome.stored == outcome.planned == 2 * 3 + 2 * 2


def _leave_a_mark_at_exit(path: str) -> int:
    import atexit
    import os
    from pathlib import Path

    atexit.register(lambda: Path(path).write_text("exit hook ran"))
    return os.getpid()


def test_a_workers_exit_hooks_run_before_it_skips_the_teardown(tmp_path):
    """Workers leave without the interpreter's teardown, but only after every exit hook
    registered while they ran tasks (a run's policy processes are closed by one)."""
    from harness.running.executors import LocalExecutor

    marks = [str(tmp_path / f"mark{i}") for i in range(6)]
    with LocalExecutor(2) as executor:
        pids = set(executor.run(_leave_a_mark_at_exit, [(mark,) for mark in marks]))
    assert len(pids) >= 1
    assert all(open(mark).read() == "exit hook ran" for mark in marks)
