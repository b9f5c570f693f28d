"""A Dask cluster without a shared filesystem: a real `dask scheduler` and two `dask worker`
processes on loopback, each in a mount namespace (bubblewrap) where the client's results
folder, with its instance cache, is an empty tmpfs. Instances and models reach the workers
through the cluster; what they render and train comes back the same way."""

import shutil
import sqlite3
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from harness import pipeline  # noqa: E402
from harness.containment.bwrap import bwrap_status  # noqa: E402
from harness.spec.suite import load_suite  # noqa: E402
from bench.loopback_cluster import Cluster  # noqa: E402
from tests.conftest import ROOT  # noqa: E402

pytestmark = pytest.mark.skipif(not bwrap_status()[0], reason="needs bubblewrap to hide the folders from the workers")

REPORTED = ("table.csv", "scores.csv", "compare.csv")


def _entries(folder: Path, kind: str) -> list[Path]:
    return [p for p in folder.rglob(f"infogather/{kind}/*") if not p.name.startswith(".")]


def _quickstart_on(address: str, tmp_path: Path):
    text = (ROOT / "suites" / "quickstart.yaml").read_text()
    path = tmp_path / "quickstart.yaml"
    path.write_text(text + f"\nexecutor: {{kind: dask, address: '{address}'}}\n")
    return load_suite(path)


@pytest.fixture(scope="module")
def local_quickstart(tmp_path_factory):
    """The quickstart run on the local pool: the reference."""
    out = tmp_path_factory.mktemp("local")
    pipeline.run(load_suite(ROOT / "suites" / "quickstart.yaml"), out, workers=2)
    return out / "quickstart"


@pytest.mark.slow
def test_workers_that_cannot_see_the_results_folder_give_the_local_table(tmp_path, local_quickstart):
    import json

    hidden = tmp_path / "results"
    hidden.mkdir()
    cluster = Cluster(tmp_path, hidden)
    try:
        outcome = pipeline.run(_quickstart_on(cluster.address, tmp_path), hidden)
    finally:
        cluster.close()
    assert not outcome.failures
    for name in REPORTED:
        assert (hidden / "quickstart" / name).read_bytes() == (local_quickstart / name).read_bytes(), name
    # the workers rendered and trained in their own folders and were sent what they lacked
    assert _entries(tmp_path / "w0", "instances") and _entries(tmp_path / "w1", "instances")
    assert _entries(tmp_path / "w0", "models") or _entries(tmp_path / "w1", "models")
    workers = json.loads((hidden / "quickstart" / "manifest.json").read_text())["isolation"]["workers"]
    assert len(workers) == 2
    assert all(w["policies"] == "a fresh bubblewrap sandbox per episode" for w in workers.values())


@pytest.mark.slow
def test_a_worker_killed_during_the_episodes_loses_nothing(tmp_path, local_quickstart):
    hidden = tmp_path / "results"
    hidden.mkdir()
    cluster = Cluster(tmp_path, hidden)
    store = hidden / "quickstart" / "episodes.sqlite"
    killed = threading.Event()

    def kill_after_some_episodes():
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            try:
                with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as db:
                    if db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0] >= 30:
                        cluster.kill_worker(0)
                        killed.set()
                        return
            except sqlite3.Error:
                pass
            time.sleep(0.2)

    watcher = threading.Thread(target=kill_after_some_episodes, daemon=True)
    watcher.start()
    try:
        outcome = pipeline.run(_quickstart_on(cluster.address, tmp_path), hidden)
    finally:
        watcher.join(timeout=5)
        cluster.close()
    assert killed.is_set(), "the run ended before a worker could be killed"
    assert not outcome.failures and outcome.stored == outcome.planned
    for name in REPORTED:
        assert (hidden / "quickstart" / name).read_bytes() == (local_quickstart / name).read_bytes(), name


def test_an_entry_altered_in_a_workers_folder_is_fetched_again_never_used(tmp_path):
    """A worker's copy of an instance is checked against its content hash each time a task
    takes it: an altered file is replaced by the sent bytes (and the entry loads)."""
    from harness.running import transport
    from harness.sensing.instance import build_instance, load_instance
    from tests.conftest import dataset_2d

    ds = dataset_2d("parallel_lines", 12, n_rays=31)
    client_cache = tmp_path / "client"
    instance = build_instance(ds, 0, client_cache)
    packed = transport.pack(client_cache / instance.key)
    shipment = transport.Shipment(packed.name, packed.digest, "instances", "payload-key")
    transport.set_worker_root(tmp_path / "worker")

    def take():
        return transport.delivered(transport.instance_folder, (shipment, instance.key), {"payload-key": packed})

    before = transport.received()["bytes"]
    folder = take()
    assert transport.received()["bytes"] == before + packed.size  # fetched: the worker had none
    take()
    assert transport.received()["bytes"] == before + packed.size  # its own copy, hash checked
    ranges = folder / instance.key / "ranges.npy"
    data = bytearray(ranges.read_bytes())
    data[-1] ^= 0xFF
    ranges.write_bytes(bytes(data))
    assert transport.digest_of(folder / instance.key) != packed.digest
    take()
    assert transport.received()["bytes"] == before + 2 * packed.size  # fetched again
    assert transport.digest_of(folder / instance.key) == packed.digest
    assert load_instance(instance.key, folder) is not None
    # bytes that do not match the hash they were sent under are refused, not written
    shutil.rmtree(folder / instance.key)
    bad = transport.Packed(packed.name, True, {**packed.files, "ranges.npy": bytes(data)}, packed.digest)
    with pytest.raises(transport.TransferError):
        transport.delivered(transport.instance_folder, (shipment, instance.key), {"payload-key": bad})
    assert not (folder / instance.key).exists()


def test_a_worker_that_cannot_sandbox_is_refused_under_isolation_sandbox_and_named_in_the_manifest(write_suite):
    from types import SimpleNamespace

    from harness.errors import HarnessError
    from harness.reporting.manifest import worker_isolation
    from harness.running.workers import check_workers
    from tests.conftest import TINY_SUITE

    records = {"tcp://10.0.0.2:1": {"host": "a", "sandbox": True},
               "tcp://10.0.0.3:1": {"host": "b", "sandbox": False, "why": "bubblewrap (bwrap) is not installed"}}
    cluster = SimpleNamespace(worker_records=records)
    check_workers(load_suite(write_suite(TINY_SUITE + "isolation: process\n")), cluster)  # plain processes there
    with pytest.raises(HarnessError, match=r"Dask worker tcp://10\.0\.0\.3:1 \(b\) cannot sandbox"):
        check_workers(load_suite(write_suite(TINY_SUITE + "isolation: sandbox\n", "s.yaml")), cluster)
    record = worker_isolation("process", records)
    assert record["tcp://10.0.0.2:1"]["policies"] == "a fresh bubblewrap sandbox per episode"
    assert record["tcp://10.0.0.3:1"]["policies"].startswith("a fresh plain process")
    assert "not installed" in record["tcp://10.0.0.3:1"]["why"]


@pytest.mark.slow
def test_one_learners_rollins_on_workers_that_cannot_see_the_cache_train_the_same_forests(tmp_path):
    """A single model fitted here with its roll-ins on the cluster: each roll-in's world is a
    shipment (the workers cannot see the cache) and the policy a scattered future, both in
    the same task; the forests are those of a fit in this process."""
    import numpy as np

    from harness.contracts.learner import TrainSplit
    from harness.running.dask_executor import DaskExecutor
    from harness.running.executors import instance_where
    from harness.running.training import InstanceHandle, _executor_map
    from harness.sensing.instance import build_instance
    from harness.spec.config import ProblemSpec
    from learners.aggrevate import RewardAgg
    from tests.conftest import dataset_2d

    hidden = tmp_path / "cache"
    ds = dataset_2d("parallel_lines", 25, n_rays=61)
    instances = tuple(build_instance(ds, seed, hidden) for seed in range(4))
    params = dict(iterations=2, rollins=6, regressor_params={"n_estimators": 5, "min_samples_leaf": 3},
                  random_state=2)
    serial = RewardAgg(**params).fit(TrainSplit(instances, frozenset()), ProblemSpec(T=4))
    with Cluster(tmp_path, hidden) as cluster, DaskExecutor(address=cluster.address) as executor:
        assert executor.ships
        handles = tuple(InstanceHandle(ds, seed, inst.key, instance_where(executor, hidden, inst.key))
                        for seed, inst in zip(range(4), instances))
        split = TrainSplit(instances, frozenset(), handles=handles, map=_executor_map(executor),
                           shares=executor.share)
        pooled = RewardAgg(**params).fit(split, ProblemSpec(T=4))
        received = executor.received()
    assert [h["validation"] for h in pooled.history_] == [h["validation"] for h in serial.history_]
    x = np.random.default_rng(0).uniform(size=(20, 15))
    np.testing.assert_array_equal(pooled.policy_.regressors[0].predict(x), serial.policy_.regressors[0].predict(x))
    assert sum(r["entries"] for r in received.values()) >= 4  # every world reached a worker through the cluster
