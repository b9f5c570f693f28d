"""Per-step information gain reuses the rays that cross no changed voxel: the values are
exactly those of a fresh evaluation, step after step, for all nodes or a subset."""

import numpy as np
import pytest

from harness.belief import belief_factory, occupancy
from harness.sensing.instance import HIT_NONE
from tests.conftest import instance_2d


@pytest.fixture(scope="module")
def lines():
    return instance_2d("parallel_lines", 40, seed=2, n_rays=91)


@pytest.fixture(autouse=True)
def index_small_graphs(monkeypatch):
    """These tests exercise the index on a small graph, which by default is not indexed."""
    monkeypatch.setattr(occupancy, "INDEX_MIN_RAYS", 0)


def _scan(belief, instance, node):
    return belief.update(instance.positions[node], instance.rotations[node], instance.directions,
                         instance.ranges[node], instance.hit_kind[node] != HIT_NONE)


def test_incremental_equals_fresh_at_every_step(lines):
    belief = belief_factory(None)(lines)
    rng = np.random.default_rng(0)
    for step, node in enumerate(rng.permutation(lines.n_nodes)[:14]):
        _scan(belief, lines, node)
        nodes = np.arange(lines.n_nodes) if step % 3 else np.sort(rng.choice(lines.n_nodes, 7, replace=False))
        incremental = belief.ig_nodes(nodes)
        fresh = belief.ig(lines.positions[nodes], lines.rotations[nodes])
        np.testing.assert_array_equal(incremental, fresh)
    # the reuse is real: late in the episode most rays are not walked again
    belief.ig_nodes(np.arange(lines.n_nodes))
    _scan(belief, lines, 0)
    _scan(belief, lines, 0)  # the same scan again: mostly clamped voxels, few changes
    changed = np.flatnonzero(belief.stamps == belief.version)
    offsets, ray_ids = belief.node_rays.index()
    flagged = np.unique(np.concatenate([ray_ids[offsets[c]:offsets[c + 1]] for c in changed] or [[]]))
    assert len(flagged) < belief.node_rays.n_rays  # not everything is re-walked


def test_stamps_follow_the_values_that_change(lines):
    belief = belief_factory(None)(lines)
    for node in (3, 3, 3, 3, 3, 3, 3, 8):
        table = belief.ig_table.copy()
        _scan(belief, lines, node)
        changed = np.any(table != belief.ig_table, axis=1)
        np.testing.assert_array_equal(belief.stamps == belief.version, changed)
    assert not (belief.stamps == 0).all()


def test_a_belief_asked_once_builds_no_index(lines):
    belief = belief_factory(None)(lines)
    rays = belief.node_rays
    rays._index = None  # as on a fresh pose graph
    _scan(belief, lines, 1)
    belief.ig_nodes(np.array([2, 5]))
    assert not rays.indexed
    _scan(belief, lines, 2)
    belief.ig_nodes(np.array([2, 5]))
    assert rays.indexed


def test_which_pose_graphs_are_indexed(lines, monkeypatch):
    """By default: every 2D graph (a planar scan changes few voxels), and 3D graphs of at
    least INDEX_MIN_RAYS rays; the values are the same either way."""
    from harness.spec.config import DatasetSpec, PoseGraphSpec
    from harness.sensing.instance import render_instance
    from harness.spec.suite import resolve_dataset

    monkeypatch.setattr(occupancy, "INDEX_MIN_RAYS", 64_000)
    desk = render_instance(resolve_dataset(DatasetSpec(name="d", world="office_desk", test=1,
                                                       pose_graph=PoseGraphSpec(kind="dome", n=8, radius=1.3),
                                                       sensor={"kind": "depth_camera", "width": 40, "height": 30}),
                                           None), 0)
    for instance, indexed in ((desk, False), (lines, True)):
        belief = belief_factory(None)(instance)
        belief.node_rays._index = None
        for node in (1, 2, 3):
            _scan(belief, instance, node)
            incremental = belief.ig_nodes(np.arange(instance.n_nodes))
            np.testing.assert_array_equal(incremental, belief.ig(instance.positions, instance.rotations))
        assert belief.node_rays.indexed == indexed


def test_mark_dirty_flags_exactly_the_crossing_rays_unless_most_would_be(lines):
    from harness.belief.ig_kernels import mark_dirty

    belief = belief_factory(None)(lines)
    offsets, ray_ids = belief.node_rays.index()
    changed = np.flatnonzero(np.diff(offsets) > 0)[::97][:5]
    crossing = np.unique(np.concatenate([ray_ids[offsets[c]:offsets[c + 1]] for c in changed]))
    crossings = int(sum(offsets[c + 1] - offsets[c] for c in changed))
    dirty = np.zeros(belief.node_rays.n_rays, np.bool_)
    mark_dirty(changed, offsets, ray_ids, dirty, crossings)  # at the threshold: each ray flagged on its own
    np.testing.assert_array_equal(np.flatnonzero(dirty), crossing)
    assert len(crossing) < len(dirty)
    dirty[:] = False
    mark_dirty(changed, offsets, ray_ids, dirty, crossings - 1)  # over it: every ray
    assert dirty.all()
