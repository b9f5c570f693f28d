"""Executors are a registry kind: a plug-in executor that follows the `Executor` protocol
is one module and one registration, and runs a suite to the same results."""

import textwrap

from harness import pipeline
from harness.running.dask_executor import DaskExecutor
from harness.running.executors import Executor, LocalExecutor
from harness.spec.suite import load_suite
from tests.conftest import TINY_SUITE

PLUGIN = '''
"""An executor that runs every task in this process, in order, and counts them."""
from harness import register


class Counting:
    ran = 0

    def __init__(self, workers=None, plugins=None, address=None):
        self.workers = 1
        self.kernel_threads = None  # in-process: this thread's

    @property
    def pooled(self):
        return False

    def run(self, fn, arg_tuples):
        for args in arg_tuples:
            Counting.ran += 1
            yield fn(*args)

    def share(self, value):
        return value

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        return None


register("executor", "counting", "counting_executor:Counting", "in-process, counting its tasks")
'''


def test_the_built_in_executors_follow_the_protocol():
    assert isinstance(LocalExecutor(1), Executor) and isinstance(DaskExecutor(1), Executor)


def test_a_plugin_executor_runs_a_suite_to_the_same_scores(tmp_path, write_suite, monkeypatch):
    import sys

    from harness import registry

    # the registration and the module last for this test only
    monkeypatch.setitem(registry._REGISTRY, "executor", dict(registry._REGISTRY["executor"]))
    monkeypatch.setitem(sys.modules, "counting_executor", None)
    monkeypatch.delitem(sys.modules, "counting_executor")
    (tmp_path / "counting_executor.py").write_text(textwrap.dedent(PLUGIN))
    local = load_suite(write_suite(TINY_SUITE))
    pipeline.run(local, tmp_path / "local", workers=1)
    counted = load_suite(write_suite(TINY_SUITE + "executor: {kind: counting}\nplugins: [counting_executor]\n",
                                     "counted.yaml"))
    outcome = pipeline.run(counted, tmp_path / "counted")
    counting_executor = sys.modules["counting_executor"]
    assert counting_executor.Counting.ran == outcome.planned + outcome.rendered  # every episode and render
    assert (tmp_path / "counted" / "tiny" / "scores.csv").read_bytes() == \
           (tmp_path / "local" / "tiny" / "scores.csv").read_bytes()


def test_an_unknown_executor_is_a_one_line_error(write_suite):
    import pytest

    from harness.errors import HarnessError

    with pytest.raises(HarnessError, match=r"executor\.kind.*'locl'.*local"):
        load_suite(write_suite(TINY_SUITE + "executor: {kind: locl}\n"))
