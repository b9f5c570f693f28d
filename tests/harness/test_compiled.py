"""The kernels with a parallel loop run numba's parallel variant where the calling
thread's kernel budget has several threads and their serial variant where it has one
(`harness.compiled`): the two give the same results bit for bit, keep cache entries of
their own, and a policy process gets the budget of the thread that starts it."""

import textwrap

import numba
import numpy as np
import pytest

from harness.belief import belief_factory, ig_kernels, kernels, metrics
from harness.compiled import ThreadedKernel
from harness.running.isolation import sensor_geometry
from harness.containment.sandbox import Child
from harness.sensing import surface
from harness.sensing.instance import render_instance
from tests.conftest import dataset_2d

THREADED = [surface.surface_mask, kernels.mark_scan, kernels.integrate_marks, ig_kernels.ig_rays,
            ig_kernels.ig_sequences, ig_kernels.ray_sequences, ig_kernels.index_sequences, ig_kernels.mark_dirty,
            ig_kernels.reduce_views, metrics.reduce_extras]
several_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread here")


class budget:
    """numba's thread count for the calling thread, `threads` inside the block."""

    def __init__(self, threads: int):
        self.threads = threads

    def __enter__(self):
        self.before = numba.get_num_threads()
        numba.set_num_threads(self.threads)

    def __exit__(self, *exc):
        numba.set_num_threads(self.before)


def _trace(dataset, threads: int) -> list[np.ndarray]:
    """Everything the threaded kernels compute on one world, under a budget of `threads`:
    its surface voxels, the belief after six measurements, the IG of every node after each
    (the voxel sequences, their index and the dirty rays), and of a few free poses."""
    with budget(threads):
        instance = render_instance(dataset, 0)
        geometry = sensor_geometry(instance)
        belief = belief_factory(None)(geometry)
        out = [instance.surface.copy()]
        nodes = np.arange(instance.n_nodes)
        for node in range(6):
            belief.update(instance.positions[node], instance.rotations[node], instance.directions,
                          instance.ranges[node], instance.hit_kind[node] >= 0)
            out += [belief.log_odds.copy(), belief.prob.copy(), belief.ig_nodes(nodes).copy()]
        out.append(belief.ig(instance.positions[:3], instance.rotations[:3]).copy())
    return out


@several_threads
@pytest.mark.parametrize("world", ["parallel_lines", "blocks"])
def test_the_serial_and_the_parallel_variants_give_the_same_results(world):
    dataset = dataset_2d(world, 40, n_rays=91)
    serial, parallel = _trace(dataset, 1), _trace(dataset, numba.config.NUMBA_NUM_THREADS)
    assert len(serial) == len(parallel)
    for a, b in zip(serial, parallel):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=True)
    assert any(np.count_nonzero(a) for a in serial[3::3])  # some node had information left to gain


@several_threads
def test_each_budget_runs_its_own_variant():
    kernel = ig_kernels.reduce_views
    sums = np.ones((6, ig_kernels.N_SUMS))
    with budget(1):
        assert kernel.dispatcher() is kernel.serial
        kernel(sums, np.arange(2), 3)
        assert kernel.serial.signatures
    with budget(2):
        assert kernel.dispatcher() is kernel.parallel
        kernel(sums, np.arange(2), 3)
        assert kernel.parallel.signatures
    assert kernel.dispatcher(1) is kernel.serial and kernel.dispatcher(2) is kernel.parallel


def test_every_parallel_kernel_is_threaded_and_its_variants_are_cached_apart():
    """Without their own cache files the parallel dispatcher would load the serial code
    (numba keys its cache by the function's bytecode, not by `parallel`)."""
    for kernel in THREADED:
        assert isinstance(kernel, ThreadedKernel), kernel
        assert kernel.parallel.targetoptions.get("parallel") and not kernel.serial.targetoptions.get("parallel")
        paths = {kernel.parallel._cache._cache_file._index_path, kernel.serial._cache._cache_file._index_path}
        assert len(paths) == 2, kernel
    assert metrics.ray_kernel(("a",) * 0) is ig_kernels.ig_rays


SERVER = '''
import numba


class Budget:
    def __call__(self, request):
        return numba.get_num_threads()
'''


@several_threads
def test_a_policy_process_gets_the_kernel_budget_of_the_thread_that_starts_it(tmp_path):
    (tmp_path / "budget_server.py").write_text(textwrap.dedent(SERVER))
    for threads in (1, 2):
        with budget(threads):
            child = Child(folders=[tmp_path], sandbox=False)
        try:
            child.call("budget_server:Budget", timeout=60)
            assert child.call("threads?", timeout=60) == threads
        finally:
            child.close()
