"""The local pool's workers are forked from a fork server that holds the libraries
(`harness.running.preloaded`), yet each behaves as a spawned worker would: it has the
environment of the process that started its pool, and it imports the harness's modules
and the plug-ins from their files as they are when it starts."""

import os
import sys

from harness.running.executors import LocalExecutor


def _worker_view(name: str):
    """What a worker sees: its libraries, an environment variable, a plug-in's value."""
    import importlib

    held = {m: m in sys.modules for m in ("trimesh", "numba", "matplotlib.pyplot", "harness.sensing.bullet")}
    value = importlib.import_module(name).VALUE if name else None
    return os.getpid(), held, os.environ.get("POOL_TEST_VARIABLE"), value


def _views(name: str = "", workers: int = 2) -> list:
    with LocalExecutor(workers, [name] if name else None) as executor:
        return list(executor.run(_worker_view, [(name,)] * 4))


def test_workers_start_with_the_libraries_and_without_the_harness_modules_behind_them():
    for _, held, _, _ in _views():
        assert held["trimesh"] and held["numba"] and held["matplotlib.pyplot"], held
        assert not held["harness.sensing.bullet"], "the fork server kept a module of the harness"


def test_a_pool_started_after_the_environment_changed_sees_the_new_value(monkeypatch):
    monkeypatch.setenv("POOL_TEST_VARIABLE", "first")
    assert {view[2] for view in _views()} == {"first"}
    monkeypatch.setenv("POOL_TEST_VARIABLE", "second")
    assert {view[2] for view in _views()} == {"second"}
    monkeypatch.delenv("POOL_TEST_VARIABLE")
    assert {view[2] for view in _views()} == {None}


def test_a_plugin_edited_between_two_pools_of_one_process_is_imported_as_edited(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    plugin = tmp_path / "pool_test_plugin.py"
    plugin.write_text("VALUE = 1\n")
    assert {view[3] for view in _views("pool_test_plugin")} == {1}
    plugin.write_text("VALUE = 22  # edited\n")
    assert {view[3] for view in _views("pool_test_plugin")} == {22}


def test_a_run_that_names_no_workers_takes_the_environments_count_else_one_per_core(monkeypatch):
    from harness.running.workers import cores, kernel_threads

    monkeypatch.setenv("INFOGATHER_WORKERS", "64")
    assert LocalExecutor().workers == 64 and LocalExecutor(2).workers == 2  # no pool before it is entered
    assert kernel_threads(2) == max(1, cores() // 2)  # the kernels share the cores, not the default count
    monkeypatch.delenv("INFOGATHER_WORKERS")
    assert LocalExecutor().workers == cores()
    with LocalExecutor(1) as executor:  # one worker: in this process
        assert {pid for pid, *_ in executor.run(_worker_view, [("",)] * 2)} == {os.getpid()}
