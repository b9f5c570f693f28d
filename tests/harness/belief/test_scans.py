"""A measurement integrated again reads its voxel marks from the per-process cache: the
belief is bit for bit what a fresh traversal gives, the cache stays within its bytes, and
an isolated policy's process starts each episode without another episode's marks."""

import numpy as np
import pytest

from harness.belief import belief_factory, scans
from harness.belief.kernels import mark_scan, pack_marks, unpack_marks
from harness.spec.config import DatasetSpec, PolicySpec, PoseGraphSpec, ProblemSpec
from harness.sensing.instance import HIT_NONE, render_instance
from harness.spec.suite import resolve_dataset


@pytest.fixture(scope="module")
def desk():
    spec = DatasetSpec(name="d", world="office_desk", test=1, pose_graph=PoseGraphSpec(kind="dome", n=12, radius=1.3),
                       sensor={"kind": "depth_camera", "width": 40, "height": 30})
    return render_instance(resolve_dataset(spec, None), 0)


@pytest.fixture(autouse=True)
def empty_cache(monkeypatch):
    """An empty cache that keeps every measurement (these desk scans are small)."""
    monkeypatch.setattr(scans, "MIN_CROSSINGS", 0)
    scans.clear()
    yield
    scans.clear()


def _scan(belief, instance, node):
    return belief.update(instance.positions[node], instance.rotations[node], instance.directions,
                         instance.ranges[node], instance.hit_kind[node] != HIT_NONE)


def _state(belief):
    return (belief.log_odds, belief.prob, belief.ig_table, belief.known, belief.stamps, belief.palette.codes,
            belief.palette.rows[:belief.palette.size], belief._scan_mark)


def test_a_repeated_measurement_updates_as_a_fresh_traversal(desk):
    reused, fresh = belief_factory(None)(desk), belief_factory(None)(desk)
    nodes = (0, 3, 0, 5, 3, 3, 0, 7)
    for step, node in enumerate(nodes):
        assert _scan(reused, desk, node) == _scan(fresh, desk, node)
        for a, b in zip(_state(reused), _state(fresh)):
            np.testing.assert_array_equal(a, b)
        assert scans.cached() == len(set(nodes[:step + 1]))  # the repeats were read from the cache
        np.testing.assert_array_equal(reused.ig_nodes(np.arange(12)), fresh.ig_nodes(np.arange(12)))


def test_cached_marks_are_the_traversal_marks(desk):
    belief = belief_factory(None)(desk)
    node = 4
    ends = desk.positions[node] + (np.asarray(desk.directions) @ desk.rotations[node].T) * desk.ranges[node][:, None]
    args = (np.asarray(desk.positions[node], float), np.ascontiguousarray(ends),
            np.ascontiguousarray(desk.hit_kind[node] != HIT_NONE), belief._lo, belief.grid.voxel_size, belief._shape)
    direct = np.zeros(desk.grid.size, np.int8)
    mark_scan(direct, *args)
    assert set(np.unique(direct)) == {0, 1, 2}
    for _ in range(2):  # traversed, then from the cache
        marks = np.zeros(desk.grid.size, np.int8)
        scans.mark(marks, *args)
        np.testing.assert_array_equal(marks, direct)
    assert scans.cached() == 1
    # the same rays with other returns, or on another grid, are other measurements
    hit = args[2].copy()
    hit[::3] = ~hit[::3]
    shape = args[5] - np.array([0, 0, 9])
    for other in (args[:2] + (hit,) + args[3:], args[:5] + (shape,)):
        size = int(np.prod(other[5]))
        direct, marks = np.zeros(size, np.int8), np.zeros(size, np.int8)
        mark_scan(direct, *other)
        scans.mark(marks, *other)
        np.testing.assert_array_equal(marks, direct)
    assert scans.cached() == 3


@pytest.mark.parametrize("n", [1, 4, 4099, 4102])
def test_packing_round_trips_every_mark(n):
    marks = np.random.default_rng(n).integers(0, 3, n).astype(np.int8)
    packed = np.empty((n + 3) // 4, np.uint8)
    pack_marks(marks, packed)
    back = np.full(n, 7, np.int8)
    unpack_marks(packed, back)
    np.testing.assert_array_equal(back, marks)


def test_the_cache_stays_within_its_bytes(desk, monkeypatch):
    per_scan = (desk.grid.size + 3) // 4
    monkeypatch.setattr(scans, "CACHE_BYTES", 3 * per_scan)
    belief = belief_factory(None)(desk)
    for node in range(6):
        _scan(belief, desk, node)
    assert scans.cached() == 3
    monkeypatch.setattr(scans, "CACHE_BYTES", per_scan - 1)  # no room for one: nothing is kept
    scans.clear()
    _scan(belief, desk, 0)
    assert scans.cached() == 0


def test_an_isolated_episode_starts_without_other_marks(desk):
    from harness.running.isolation import SensorGeometry
    from harness.running.policy_process import _Session

    _scan(belief_factory(None)(desk), desk, 2)  # another episode's measurement in this process
    assert scans.cached() == 1
    geometry = SensorGeometry(desk.grid, np.array(desk.directions), tuple(desk.image_shape), float(desk.max_range),
                              np.array(desk.positions), np.array(desk.rotations))
    session = _Session(PolicySpec(id="rear_side_voxel"), None, geometry, None, np.random.default_rng(0), 0,
                       ProblemSpec(kind="hidden_unc", T=3), desk.distances)
    assert scans.cached() == 0
    session.act([(2, desk.ranges[2], desk.hit_kind[2] != HIT_NONE, None)], 1, (0, 2), 0.0, np.ones(12, np.bool_))
    assert scans.cached() == 1  # its own measurement only


def test_a_cheap_measurement_is_traversed_every_time(desk, monkeypatch):
    monkeypatch.setattr(scans, "MIN_CROSSINGS", 10**9)
    kept, traversed = belief_factory(None)(desk), belief_factory(None)(desk)
    for node in (1, 1, 6):
        _scan(traversed, desk, node)
    assert scans.cached() == 0
    monkeypatch.setattr(scans, "MIN_CROSSINGS", 0)
    for node in (1, 1, 6):
        _scan(kept, desk, node)
    assert scans.cached() == 2
    for a, b in zip(_state(kept), _state(traversed)):
        np.testing.assert_array_equal(a, b)


def test_a_belief_integrated_from_packed_marks_equals_one_that_traversed_the_rays(desk):
    """What a policy process is sent (the marks the harness traversed once per world)
    updates its belief exactly as the traversal would, step after step."""
    from harness.belief.occupancy import scan_ends

    traversed, sent = belief_factory(None)(desk), belief_factory(None)(desk)
    grid = desk.grid
    for node in (0, 5, 2, 5):
        _scan(traversed, desk, node)
        hit = desk.hit_kind[node] != HIT_NONE
        ends = scan_ends(desk.positions[node], desk.rotations[node], desk.directions, desk.ranges[node])
        packed = scans.packed_marks(desk.positions[node], ends, hit, np.asarray(grid.lo, float), grid.voxel_size,
                                    np.asarray(grid.shape, np.int64))
        assert packed is not None
        sent.integrate_packed(packed)
        for a, b in zip(_state(traversed), _state(sent)):
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(traversed.ig_nodes(np.arange(desk.n_nodes)), sent.ig_nodes(np.arange(desk.n_nodes)))
