"""The pose-graph IG kernel walks stored voxel sequences through the belief's palette: the
palette holds the table's rows bit for bit, the sequences are the voxels the stepping
kernel walks, and the sums are bit for bit those of `ig_rays`."""

import math

import numpy as np
import pytest

from harness.belief import belief_factory, node_rays, palette
from harness.belief.ig_kernels import (N_SUMS, ig_rays, ig_sequences, index_sequences, ray_sequences,
                                       sequence_strides)
from harness.belief.kernels import traverse
from harness.spec.config import BeliefSpec, DatasetSpec, PoseGraphSpec
from harness.sensing.instance import HIT_NONE, render_instance
from harness.spec.suite import resolve_dataset
from tests.conftest import instance_2d


@pytest.fixture(scope="module")
def desk():
    spec = DatasetSpec(name="d", world="office_desk", test=1, pose_graph=PoseGraphSpec(kind="dome", n=12, radius=1.3),
                       sensor={"kind": "depth_camera", "width": 40, "height": 30})
    return render_instance(resolve_dataset(spec, None), 0)


def _scan(belief, instance, node):
    belief.update(instance.positions[node], instance.rotations[node], instance.directions, instance.ranges[node],
                  instance.hit_kind[node] != HIT_NONE)


def test_palette_rows_are_the_table_rows(desk):
    belief = belief_factory(None)(desk)
    assert belief.palette.size == 1  # the prior
    for node in (0, 1, 1, 1, 1, 5, 7):
        _scan(belief, desk, node)
        assert belief.palette.valid
        np.testing.assert_array_equal(belief.palette.rows[belief.palette.codes].view(np.uint32),
                                      belief.ig_table.view(np.uint32))
    assert 3 < belief.palette.size < 200
    rows = belief.palette.rows[: belief.palette.size].view(np.uint64)
    assert len(np.unique(rows)) == len(rows)  # each row coded once


def test_a_crowded_palette_still_codes_every_row(desk, monkeypatch):
    monkeypatch.setattr(palette, "CAPACITY", 16)  # 32 hash slots: rows collide
    belief = belief_factory(None)(desk)
    values = np.linspace(0.1, 0.9, 15)
    rng = np.random.default_rng(2)
    belief.set_probabilities(rng.choice(values, belief.grid.size), np.ones(belief.grid.size, bool))
    assert belief.palette.valid and belief.palette.size == 15
    np.testing.assert_array_equal(belief.palette.rows[belief.palette.codes].view(np.uint32),
                                  belief.ig_table.view(np.uint32))


def test_the_update_computes_p_and_h_from_each_voxel_own_value(desk):
    """The update caches p and H per log-odds value: each voxel still gets its own value's."""
    belief = belief_factory(None)(desk)
    for node in (0, 1, 2, 1, 4, 4, 4, 4, 4, 9, 11, 3):
        _scan(belief, desk, node)
    known = belief.known
    assert len(np.unique(belief.log_odds[known])) > 20
    values, where = np.unique(belief.log_odds[known], return_inverse=True)
    p = np.array([1.0 / (1.0 + math.exp(-v)) for v in values])  # the C library's exp, as the kernel's
    h = np.array([-q * math.log(q) - (1.0 - q) * math.log(1.0 - q) for q in p])
    np.testing.assert_array_equal(belief.prob[known], p[where])
    np.testing.assert_array_equal(belief.ig_table[known, 0], p[where].astype(np.float32))
    np.testing.assert_array_equal(belief.ig_table[known, 1], h[where].astype(np.float32))


def test_a_scan_of_many_new_values_codes_them_all(desk):
    """Hand-set probabilities of 3000 values: a scan moves each voxel it crosses to a value
    of its own, far more new rows per block of the update than it lists."""
    belief = belief_factory(None)(desk)
    rng = np.random.default_rng(3)
    belief.set_probabilities(rng.choice(np.linspace(0.2, 0.8, 3000), belief.grid.size), np.ones(belief.grid.size, bool))
    size = belief.palette.size
    _scan(belief, desk, 4)
    assert belief.palette.valid and belief.palette.size > size + 1000
    np.testing.assert_array_equal(belief.palette.rows[belief.palette.codes].view(np.uint32),
                                  belief.ig_table.view(np.uint32))


def test_scans_that_overflow_the_palette_fall_back_to_the_table(desk, monkeypatch):
    coded = belief_factory(None)(desk)  # a palette of the usual capacity
    monkeypatch.setattr(palette, "CAPACITY", 6)
    belief = belief_factory(None)(desk)
    for node in (0, 1, 2, 3):
        _scan(belief, desk, node)
        _scan(coded, desk, node)
        if belief.palette.valid:
            np.testing.assert_array_equal(belief.palette.rows[belief.palette.codes].view(np.uint32),
                                          belief.ig_table.view(np.uint32))
    assert not belief.palette.valid and coded.palette.valid
    np.testing.assert_array_equal(belief.ig_nodes(np.arange(desk.n_nodes)), belief.ig(desk.positions, desk.rotations))
    np.testing.assert_array_equal(belief.ig(desk.positions, desk.rotations), coded.ig(desk.positions, desk.rotations))


def test_too_many_distinct_rows_fall_back_to_the_table(desk, monkeypatch):
    monkeypatch.setattr(palette, "CAPACITY", 16)
    belief = belief_factory(None)(desk)
    rng = np.random.default_rng(1)
    belief.set_probabilities(rng.uniform(0.05, 0.95, belief.grid.size), rng.random(belief.grid.size) < 0.5)
    assert not belief.palette.valid
    _scan(belief, desk, 2)
    np.testing.assert_array_equal(belief.ig_nodes(np.arange(desk.n_nodes)), belief.ig(desk.positions, desk.rotations))
    belief.set_probabilities(np.full(belief.grid.size, 0.3), np.ones(belief.grid.size, bool))
    assert belief.palette.valid and belief.palette.size == 1  # a fresh palette for the new values


def test_sequences_are_the_walked_voxels(desk):
    rays = belief_factory(None)(desk).node_rays
    offsets, first, steps, strides = rays.sequences()
    out = np.empty((1000, 3), np.int64)
    rng = np.random.default_rng(0)
    for r in rng.choice(rays.n_rays, 200, replace=False):
        v, k = divmod(int(r), rays.n_dirs)
        n = traverse(rays.positions[v], rays.rotations[v] @ rays.directions[k], rays.max_range, rays.lo,
                     rays.grid.voxel_size, rays.shape, out)
        walked = np.ravel_multi_index(out[:n].T, tuple(rays.shape)) if n else np.zeros(0, np.int64)
        stored = first[r] + np.cumsum(strides[steps[offsets[r]:offsets[r + 1]]])
        np.testing.assert_array_equal(stored, walked)
    assert offsets[-1] == len(steps) and rays.nbytes >= steps.nbytes + offsets.nbytes


@pytest.mark.parametrize("belief_spec", [BeliefSpec(), BeliefSpec(semantics="rpg_ig"),
                                         BeliefSpec(visibility_stop=0.05), BeliefSpec(occupied_margin=0.2)])
def test_the_sequence_kernel_sums_what_the_stepping_kernel_sums(desk, belief_spec):
    belief = belief_factory(belief_spec)(desk)
    rays = belief.node_rays
    for node in (0, 3, 3, 8):
        _scan(belief, desk, node)
    every = np.arange(rays.n_rays)
    settings = (belief.spec.occupied_above, belief.spec.visibility_stop, belief.spec.rpg_ig, every)
    stepped, coded, stored = (np.empty((rays.n_rays, N_SUMS)) for _ in range(3))
    palette = belief.palette
    ig_rays(belief.ig_table, np.zeros(0, np.uint16), palette.rows, *rays.geometry(), *settings,
            np.ones(rays.n_rays, np.bool_), stepped)
    ig_rays(belief.ig_table, palette.codes, palette.rows, *rays.geometry(), *settings,
            np.ones(rays.n_rays, np.bool_), coded)
    np.testing.assert_array_equal(coded, stepped)  # through the palette or the table: the same sums
    dirty = np.ones(rays.n_rays, np.bool_)
    assert ig_sequences(belief.palette.codes, belief.palette.rows, *rays.sequences(), *settings, dirty,
                        stored) == rays.n_rays
    np.testing.assert_array_equal(stored, stepped)
    assert not dirty.any() and stepped[:, 1].sum() > 0 and stepped[:, 2].sum() > 0
    if not belief.spec.visibility_stop:  # rays reach occupied voxels behind unknown ones
        assert stepped[:, 4].sum() > 0


def test_a_planar_pose_graph_uses_sequences_too():
    lines = instance_2d("parallel_lines", 30, seed=4, n_rays=61)
    belief = belief_factory(None)(lines)
    for node in (0, 9, 17):
        _scan(belief, lines, node)
        np.testing.assert_array_equal(belief.ig_nodes(np.arange(lines.n_nodes)),
                                      belief.ig(lines.positions, lines.rotations))
    offsets, first, steps, strides = belief.node_rays.sequences()
    assert set(np.unique(steps)) <= {0, 1, 2, 3, 6}  # a one-voxel-thick grid never steps in z
    np.testing.assert_array_equal(strides, sequence_strides(belief.grid.shape))


def test_a_ray_outside_the_grid_has_no_voxels(desk):
    rays = belief_factory(None)(desk).node_rays
    origins = np.array([[100.0, 100.0, 100.0]])
    rotations = np.eye(3)[None]
    offsets, first = np.zeros(rays.n_dirs + 1, np.int64), np.zeros(rays.n_dirs, np.int64)
    ray_sequences(origins, rotations, rays.directions, rays.max_range, rays.lo, rays.grid.voxel_size, rays.shape,
                  offsets, first, np.zeros(0, np.uint8))
    assert not offsets.any()


@pytest.mark.parametrize("parts", [None, 1, 3, 50])
def test_the_index_lists_exactly_the_rays_that_cross_each_voxel(desk, parts):
    """Built by `parts` threads, each over a range of voxels (None: as NodeRays builds it)."""
    rays = belief_factory(None)(desk).node_rays
    ray_offsets, first, steps, strides = rays.sequences()
    if parts is None:
        rays._index = None
        offsets, ray_ids = rays.index()
    else:
        offsets = np.zeros(rays.grid.size + 1, np.int64)
        index_sequences(ray_offsets, first, steps, strides, parts, offsets, np.zeros(0, np.int32))
        np.cumsum(offsets, out=offsets)
        ray_ids = np.empty(int(offsets[-1]), np.int32)
        index_sequences(ray_offsets, first, steps, strides, parts, offsets, ray_ids)
    lengths = np.diff(ray_offsets)
    ray_of_step = np.repeat(np.arange(rays.n_rays), lengths)
    total = np.cumsum(strides[steps[: ray_offsets[-1]]])
    before = np.concatenate([[0], total])[ray_offsets[:-1]]  # the sum up to each ray's first step
    voxels = np.repeat(first, lengths) + total - np.repeat(before, lengths)
    expected = np.zeros(rays.grid.size + 1, np.int64)
    np.add.at(expected, voxels + 1, 1)
    np.testing.assert_array_equal(offsets, np.cumsum(expected))
    order = np.lexsort((ray_of_step, voxels))  # by voxel, then ray
    np.testing.assert_array_equal(ray_ids, ray_of_step[order])


def test_worlds_with_one_pose_graph_share_its_rays(desk):
    """The rays are keyed by their geometry: another world of the dataset (same dome, same
    grid) gets the same `NodeRays`, and its beliefs' values are still a fresh evaluation's."""
    other = render_instance(resolve_dataset(DatasetSpec(
        name="d", world="office_desk", test=1, pose_graph=PoseGraphSpec(kind="dome", n=12, radius=1.3),
        sensor={"kind": "depth_camera", "width": 40, "height": 30}), None), 1)
    assert other.key != desk.key
    first, second = belief_factory(None)(desk), belief_factory(None)(other)
    assert second.node_rays is first.node_rays
    for node in (2, 9, 4):
        _scan(second, other, node)
        np.testing.assert_array_equal(second.ig_nodes(np.arange(12)),
                                      second.ig(other.positions, other.rotations))
    # a smaller dome, or other ray settings, is another geometry
    assert belief_factory(BeliefSpec(ig_rays=(12, 9)))(desk).node_rays is not first.node_rays
    assert belief_factory(BeliefSpec(ig_max_range=2.0))(desk).node_rays is not first.node_rays


def test_the_geometry_key_sees_every_bit(desk):
    args = (desk.positions, desk.rotations, desk.directions, 4.0, desk.grid)
    key = node_rays.geometry_key(*args)
    assert node_rays.geometry_key(*(np.array(a, copy=True) if isinstance(a, np.ndarray) else a for a in args)) == key
    moved = np.array(desk.positions, copy=True)
    moved[5, 2] = np.nextafter(moved[5, 2], np.inf)
    assert node_rays.geometry_key(moved, *args[1:]) != key
    assert node_rays.geometry_key(desk.positions[:6], desk.rotations[:6], *args[2:]) != key
    assert node_rays.geometry_key(*args[:3], 4.5, desk.grid) != key


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copied_belief_goes_on_as_the_original(desk, how):
    """A policy that keeps or copies its belief (the harness pickles trained policies; a
    look-ahead plug-in may copy one) gets a belief that updates and evaluates as the original."""
    import copy
    import pickle

    belief = belief_factory(None)(desk)
    _scan(belief, desk, 3)
    before = belief.ig_nodes(np.arange(12))
    twin = pickle.loads(pickle.dumps(belief)) if how == "pickle" else copy.deepcopy(belief)
    assert (twin.node_rays is belief.node_rays) == (how == "deepcopy")  # pickled: the geometry, rebuilt on use
    np.testing.assert_array_equal(twin.ig_nodes(np.arange(12)), before)
    for node in (5, 8):
        _scan(twin, desk, node)
        _scan(belief, desk, node)
        np.testing.assert_array_equal(twin.ig_nodes(np.arange(12)), belief.ig_nodes(np.arange(12)))
    np.testing.assert_array_equal(twin.palette.rows, belief.palette.rows)


def test_a_new_belief_starts_at_the_prior_after_others_were_updated(desk, monkeypatch):
    """A process makes the prior's table and palette once and copies them into each new
    belief: one made after another was updated equals one made in an empty process."""
    from harness.belief import occupancy

    first = belief_factory(None)(desk)
    for node in (0, 3, 5):
        _scan(first, desk, node)
    later = belief_factory(None)(desk)
    monkeypatch.setattr(occupancy, "_PRIORS", {})
    afresh = belief_factory(None)(desk)
    np.testing.assert_array_equal(later.ig_table.view(np.uint32), afresh.ig_table.view(np.uint32))
    for name in ("codes", "_bits", "_slots", "state"):
        np.testing.assert_array_equal(getattr(later.palette, name), getattr(afresh.palette, name))
    for belief in (later, afresh):
        _scan(belief, desk, 3)
    np.testing.assert_array_equal(later.ig_nodes(np.arange(desk.n_nodes)), afresh.ig_nodes(np.arange(desk.n_nodes)))
    assert first.palette.size > later.palette.size  # the first went on with its own arrays
