"""Large task arguments shared with the workers once (`TrainSplit.share`): the tasks get
the object itself, each worker loads it once, and a learner's trained policy never travels
with its roll-in and validation tasks."""

import gc
import os
import pickle
from types import SimpleNamespace

import numpy as np
import pytest

from harness.spec.config import ProblemSpec
from harness.contracts.learner import TrainSplit
from harness.running.executors import LocalExecutor


class Counter:
    def __init__(self, payload):
        self.payload = payload
        self.calls = 0


def bump(counter):
    """A task: the shared object's use count in this worker, and its payload's sum."""
    counter.calls += 1
    return os.getpid(), counter.calls, float(counter.payload.sum())


def test_a_shared_object_is_loaded_once_per_worker_and_its_file_removed_after():
    payload = np.arange(2_000_000, dtype=np.float64)  # 16 MB
    with LocalExecutor(2) as executor:
        handle = executor.share(Counter(payload))
        assert len(pickle.dumps(handle)) < 1_000  # what each task carries
        results = list(executor.run(bump, [(handle,)] * 12))
        assert {total for *_, total in results} == {float(payload.sum())}
        by_worker = {}
        for pid, calls, _ in results:
            by_worker.setdefault(pid, []).append(calls)
        # the same object in every task of a worker: its count goes 1, 2, 3, ... there
        # (pickled with each task, every task would see a fresh one: always 1)
        assert all(sorted(counts) == list(range(1, len(counts) + 1)) for counts in by_worker.values())
        path = handle.path
        assert os.path.exists(path)
        del handle
        gc.collect()
        assert not os.path.exists(path)  # dropped in the main process: its file goes
        directory = os.path.dirname(path)
    assert not os.path.exists(directory)  # and the executor's directory with it


def test_in_process_the_object_itself_is_shared():
    value = Counter(np.zeros(3))
    with LocalExecutor(1) as executor:
        assert executor.share(value) is value
    assert TrainSplit((SimpleNamespace(key="w"),), frozenset()).share(value) is value


@pytest.mark.slow
def test_a_learner_sends_its_policy_to_the_workers_once_and_trains_the_same(tmp_path):
    """Every roll-in and validation task carries a reference, never a trained policy by
    value, and the forests are those trained in-process."""
    from harness.running.training import InstanceHandle, _executor_map
    from harness.sensing.instance import build_instance
    from learners.forward_training import RewardFT
    from learners.policy import LearnedPolicy
    from tests.conftest import dataset_2d
    from tests.learners.test_learners import SMALL_RF

    ds = dataset_2d("parallel_lines", 25, n_rays=61)
    instances = tuple(build_instance(ds, seed, tmp_path) for seed in range(4))
    handles = tuple(InstanceHandle(ds, seed, inst.key, str(tmp_path)) for seed, inst in zip(range(4), instances))
    params = dict(rollins=6, regressor_params=SMALL_RF, random_state=4)
    serial = RewardFT(**params).fit(TrainSplit(instances, frozenset()), ProblemSpec(T=4))
    carried = []
    with LocalExecutor(2) as executor:
        run = _executor_map(executor)

        def watched(fn, arg_tuples):
            carried.extend(type(a).__name__ for args in arg_tuples for a in args if isinstance(a, LearnedPolicy)
                           or type(a).__name__ == "SharedFile")
            return run(fn, arg_tuples)

        pooled = RewardFT(**params).fit(TrainSplit(instances, frozenset(), handles=handles, map=watched,
                                                   shares=executor.share), ProblemSpec(T=4))
    assert "SharedFile" in carried and "LearnedPolicy" not in carried
    assert [h.get("rows") for h in pooled.history_] == [h.get("rows") for h in serial.history_]
    assert pooled.history_[-1]["validation"] == serial.history_[-1]["validation"]
    x = np.random.default_rng(0).uniform(size=(20, 15))
    for a, b in zip(pooled.policy_.regressors, serial.policy_.regressors):
        np.testing.assert_array_equal(a.predict(x), b.predict(x))
