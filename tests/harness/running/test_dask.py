"""The Dask executor on a real LocalCluster: identical results to the local executor,
and an episode whose worker dies is retried."""

import sqlite3

import pytest

pytest.importorskip("distributed")

from harness import pipeline  # noqa: E402
from harness.spec.suite import load_suite  # noqa: E402
from tests.conftest import TINY_SUITE  # noqa: E402


def episode_rows(folder):
    db = sqlite3.connect(folder / "episodes.sqlite")
    rows = db.execute("SELECT unit_id, dataset, split, world_index, world_seed, instance_key, policy, policy_spec, "
                      "problem, episode_seed, nodes, rewards, cumulative, final_reward, travel, steps "
                      "FROM episodes ORDER BY unit_id").fetchall()
    db.close()
    return rows


DASK_SUITE = TINY_SUITE.replace("  - id: oracle_greedy\n", "  - id: oracle_greedy\n  - id: rear_side_voxel\n")


@pytest.mark.slow
def test_local_1_local_2_and_dask_give_identical_results(write_suite, tmp_path):
    local = load_suite(write_suite(DASK_SUITE))
    dask = load_suite(write_suite(DASK_SUITE + "executor: {kind: dask, workers: 2}\n", "dask.yaml"))
    pipeline.run(local, tmp_path / "one", cache_dir=tmp_path / "c1", workers=1)
    pipeline.run(local, tmp_path / "two", cache_dir=tmp_path / "c2", workers=2)
    outcome = pipeline.run(dask, tmp_path / "dask", cache_dir=tmp_path / "c3")
    assert not outcome.failures and outcome.stored == 15
    reference = episode_rows(tmp_path / "one" / "tiny")
    assert len(reference) == 15
    assert episode_rows(tmp_path / "two" / "tiny") == reference
    assert episode_rows(tmp_path / "dask" / "tiny") == reference
    table = (tmp_path / "one" / "tiny" / "table.csv").read_bytes()
    assert (tmp_path / "two" / "tiny" / "table.csv").read_bytes() == table
    assert (tmp_path / "dask" / "tiny" / "table.csv").read_bytes() == table


@pytest.mark.slow
def test_worker_death_is_retried(write_suite, tmp_path, monkeypatch):
    (tmp_path / "dying_policy.py").write_text(
        "import os\n"
        "from harness import registry\n"
        "from heuristics.random_policy import RandomPolicy\n"
        "class DiesOnce(RandomPolicy):\n"
        "    def act(self, obs, world=None):\n"
        "        marker = os.path.join(os.environ['DEATH_DIR'], 'died')\n"
        "        if not os.path.exists(marker):\n"
        "            open(marker, 'w').close()\n"
        "            os._exit(1)  # the worker process dies mid-episode\n"
        "        return super().act(obs)\n"
        "registry.register('policy', 'dies_once', 'dying_policy:DiesOnce', 'kills its worker once')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("DEATH_DIR", str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path) + ":" + __import__("os").environ.get("PYTHONPATH", ""))
    suite = TINY_SUITE.replace("  - id: oracle_greedy\n", "  - id: dies_once\n")
    # in-process, so that the policy takes its worker down with it (isolated, only its server dies)
    resolved = load_suite(write_suite(suite + "plugins: [dying_policy]\nexecutor: {kind: dask, workers: 2}\n"
                                              "isolation: none\n"))
    outcome = pipeline.run(resolved, tmp_path / "r", cache_dir=tmp_path / "cache")
    assert (tmp_path / "died").exists()
    assert not outcome.failures
    assert len(episode_rows(tmp_path / "r" / "tiny")) == 10


@pytest.mark.slow
def test_connects_to_an_existing_scheduler(write_suite, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        suite = DASK_SUITE + f"executor: {{kind: dask, address: '{cluster.scheduler_address}'}}\n"
        resolved = load_suite(write_suite(suite))
        outcome = pipeline.run(resolved, tmp_path / "r", cache_dir=tmp_path / "c")
        assert not outcome.failures and outcome.stored == 15
        pipeline.run(load_suite(write_suite(DASK_SUITE, "local.yaml")), tmp_path / "local", cache_dir=tmp_path / "c2",
                   workers=1)
        assert episode_rows(tmp_path / "r" / "tiny") == episode_rows(tmp_path / "local" / "tiny")


def test_unreachable_scheduler_is_a_clear_error(write_suite, tmp_path, capsys):
    from harness.cli import main

    suite = write_suite(DASK_SUITE + "executor: {kind: dask, address: 'tcp://127.0.0.1:9'}\n")
    code = main(["run", str(suite), "--results", str(tmp_path / "r"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_workers_with_several_threads_are_refused(write_suite, tmp_path, capsys):
    """`dask worker ... --nthreads 2` would enter numba's workqueue layer from two threads
    of one process at once: a clear refusal before anything is written."""
    from dask.distributed import LocalCluster

    from harness.cli import main

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None) as cluster:
        suite = write_suite(DASK_SUITE + f"executor: {{kind: dask, address: '{cluster.scheduler_address}'}}\n")
        code = main(["run", str(suite), "--results", str(tmp_path / "r"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "runs 2 threads" in err and "--nthreads 1" in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_a_learner_trains_the_same_on_dask_with_its_policy_scattered(tmp_path):
    """The roll-ins and validation episodes on a Dask cluster get the trained policy as a
    future scattered to every worker (`DaskExecutor.share`): the same forests and scores."""
    import numpy as np

    from harness.spec.config import ProblemSpec
    from harness.contracts.learner import TrainSplit
    from harness.running.dask_executor import DaskExecutor
    from harness.running.training import InstanceHandle, _executor_map
    from harness.sensing.instance import build_instance
    from learners.aggrevate import RewardAgg
    from tests.conftest import dataset_2d

    ds = dataset_2d("parallel_lines", 25, n_rays=61)
    instances = tuple(build_instance(ds, seed, tmp_path) for seed in range(4))
    handles = tuple(InstanceHandle(ds, seed, inst.key, str(tmp_path)) for seed, inst in zip(range(4), instances))
    params = dict(iterations=3, rollins=6, regressor_params={"n_estimators": 5, "min_samples_leaf": 3},
                  random_state=2)
    serial = RewardAgg(**params).fit(TrainSplit(instances, frozenset()), ProblemSpec(T=4))
    with DaskExecutor(workers=2) as executor:
        shared = executor.share(serial.policy_)
        assert type(shared).__name__ == "Future"
        split = TrainSplit(instances, frozenset(), handles=handles, map=_executor_map(executor),
                           shares=executor.share)
        pooled = RewardAgg(**params).fit(split, ProblemSpec(T=4))
    assert [h["validation"] for h in pooled.history_] == [h["validation"] for h in serial.history_]
    assert [h["rows"] for h in pooled.history_] == [h["rows"] for h in serial.history_]
    x = np.random.default_rng(0).uniform(size=(20, 15))
    np.testing.assert_array_equal(pooled.policy_.regressors[0].predict(x), serial.policy_.regressors[0].predict(x))
