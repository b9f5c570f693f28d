"""Voxel traversal, belief updates and the information-gain metrics on hand-built grids
with known answers; agreement with OctoMap."""

import numpy as np
import pytest

from harness.belief import OccupancyBelief, subsample_directions
from harness.spec.config import BeliefSpec
from harness.belief.kernels import METRICS, traverse
from harness.belief.kernels_reference import occlusion_aware_numpy
from harness.sensing.voxels import Grid


def cells(origin, direction, length, lo=(0, 0, 0), size=1.0, shape=(5, 5, 5)):
    direction = np.asarray(direction, float)
    direction /= np.linalg.norm(direction)
    out = np.empty((64, 3), np.int64)
    n = traverse(np.asarray(origin, float), direction, float(length), np.asarray(lo, float), size,
                 np.asarray(shape, np.int64), out)
    return [tuple(map(int, c)) for c in out[:n]]


def test_axis_aligned_rays():
    assert cells((0.5, 0.5, 0.5), (1, 0, 0), 10) == [(i, 0, 0) for i in range(5)]
    assert cells((2.5, 4.5, 1.5), (0, -1, 0), 10) == [(2, j, 1) for j in (4, 3, 2, 1, 0)]
    assert cells((1.5, 1.5, 0.2), (0, 0, 1), 2.0) == [(1, 1, 0), (1, 1, 1), (1, 1, 2)]


def test_length_stops_the_ray():
    assert cells((0.5, 0.5, 0.5), (1, 0, 0), 1.2) == [(0, 0, 0), (1, 0, 0)]
    assert cells((0.5, 0.5, 0.5), (1, 0, 0), 0.4) == [(0, 0, 0)]


def test_diagonal_rays():
    # exact diagonals cross voxel corners: ties step x, then y, then z
    assert cells((0.5, 0.5, 0.5), (1, 1, 0), 10) == [(0, 0, 0), (1, 0, 0), (1, 1, 0), (2, 1, 0), (2, 2, 0),
                                                      (3, 2, 0), (3, 3, 0), (4, 3, 0), (4, 4, 0)]
    assert cells((0.5, 0.5, 0.5), (1, 1, 1), 1.8) == [(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1)]
    # generic slope, entering from outside the grid
    assert cells((-1, 0.2, 0.5), (2, 1, 0), 10) == [(0, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0), (2, 2, 0),
                                                     (3, 2, 0), (4, 2, 0), (4, 3, 0)]


def test_grazing_rays():
    # along a voxel face (y = 1 exactly): the voxels on the upper side (floor convention)
    assert cells((0.5, 1.0, 0.5), (1, 0, 0), 10) == [(i, 1, 0) for i in range(5)]
    # nearly parallel to x, crossing y = 1 once far away
    assert cells((0.5, 0.999, 0.5), (1, 0.001 / 3.0, 0), 10) == [(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0),
                                                                  (3, 1, 0), (4, 1, 0)]


def test_rays_that_miss_or_leave_the_grid():
    assert cells((-1, -1, -1), (-1, 0, 0), 10) == []
    assert cells((6, 0.5, 0.5), (0, 1, 0), 10) == []
    assert cells((3.5, 0.5, 0.5), (1, 0, 0), 100) == [(3, 0, 0), (4, 0, 0)]


@pytest.mark.parametrize("seed", range(3))
def test_traversal_matches_dense_sampling(seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        origin = rng.uniform(-1, 6, 3)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        length = rng.uniform(0.5, 8)
        got = cells(origin, direction, length)
        t = np.linspace(0, length, 200_001)
        points = origin + t[:, None] * direction
        ijk = np.floor(points).astype(int)
        inside = np.all((ijk >= 0) & (ijk < 5), axis=1)
        expected = []
        for c in map(tuple, ijk[inside]):
            if not expected or expected[-1] != c:
                expected.append(c)
        assert got == expected


def line_belief(probabilities, known=None):
    """A 1 x 1 x n grid (voxel 1 m) with the given occupancy per voxel."""
    probabilities = np.asarray(probabilities, float)
    belief = OccupancyBelief(Grid((0.0, 0.0, 0.0), 1.0, (len(probabilities), 1, 1)))
    belief.set_probabilities(probabilities, True if known is None else known)
    return belief


def entropy(p):
    return -p * np.log(p) - (1 - p) * np.log(1 - p)


def metrics_of(belief, origin=(0.5, 0.5, 0.5), max_range=20.0):
    values = belief.ig(np.array([origin]), np.eye(3)[None], directions=np.array([[1.0, 0, 0]]), max_range=max_range)
    return dict(zip(METRICS, values[0]))


def test_metrics_fully_unknown_grid():
    belief = line_belief([0.5] * 10, known=np.zeros(10, bool))
    m = metrics_of(belief)
    geometric = np.log(2) * sum(0.5**i for i in range(10))
    assert m["average_entropy"] == pytest.approx(np.log(2))
    assert m["occlusion_aware"] == pytest.approx(geometric)
    assert m["unobserved_voxel"] == 10
    assert m["unobserved_entropy"] == pytest.approx(geometric)
    assert m["rear_side_voxel"] == 0 and m["rear_side_entropy"] == 0


def test_metrics_fully_known_free_grid():
    belief = line_belief([0.12] * 10)
    m = metrics_of(belief)
    assert m["average_entropy"] == pytest.approx(entropy(0.12))
    assert m["occlusion_aware"] == pytest.approx(entropy(0.12) * sum(0.88**i for i in range(10)))
    assert m["unobserved_voxel"] == m["unobserved_entropy"] == m["rear_side_voxel"] == m["rear_side_entropy"] == 0


def test_metrics_unknown_run_before_an_occupied_voxel():
    p = [0.12, 0.12, 0.12, 0.5, 0.5, 0.5, 0.97, 0.5, 0.5, 0.5]
    known = np.array([1, 1, 1, 0, 0, 0, 1, 0, 0, 0], bool)
    m = metrics_of(line_belief(p, known))
    visibility = np.cumprod([1.0] + [1 - x for x in p[:-1]])
    h = entropy(np.array(p))
    assert m["average_entropy"] == pytest.approx(h[:7].mean())  # the occupied voxel is included, then stop
    assert m["occlusion_aware"] == pytest.approx((visibility * h)[:7].sum())
    assert m["unobserved_voxel"] == 3
    assert m["unobserved_entropy"] == pytest.approx((visibility * h)[3:6].sum())
    assert m["rear_side_voxel"] == 1
    assert m["rear_side_entropy"] == pytest.approx((visibility * h)[3:6].sum())


def test_rear_side_needs_the_run_to_touch_the_occupied_voxel():
    p = [0.5, 0.5, 0.12, 0.97, 0.5]
    known = np.array([0, 0, 1, 1, 0], bool)
    m = metrics_of(line_belief(p, known))
    assert m["unobserved_voxel"] == 2
    assert m["rear_side_voxel"] == 0 and m["rear_side_entropy"] == 0


def test_metrics_ray_starting_inside_an_occupied_voxel():
    m = metrics_of(line_belief([0.97, 0.5, 0.5], known=np.array([1, 0, 0], bool)))
    assert m["average_entropy"] == pytest.approx(entropy(0.97))
    assert m["occlusion_aware"] == pytest.approx(entropy(0.97))
    assert m["unobserved_voxel"] == 0 and m["rear_side_voxel"] == 0


def test_metrics_ray_leaving_the_grid_and_max_range():
    belief = line_belief([0.5] * 10, known=np.zeros(10, bool))
    assert metrics_of(belief, origin=(7.5, 0.5, 0.5))["unobserved_voxel"] == 3
    assert metrics_of(belief, max_range=2.2)["unobserved_voxel"] == 3
    assert metrics_of(belief, origin=(-5, 0.5, 0.5), max_range=6.0)["unobserved_voxel"] == 1


def test_visibility_stop_truncates():
    belief = line_belief([0.5] * 10, known=np.zeros(10, bool))
    belief.spec = BeliefSpec(visibility_stop=0.1)
    # visibility after k unknown voxels is 0.5^k; it drops below 0.1 after the 4th
    assert metrics_of(belief)["unobserved_voxel"] == 4


def test_update_marks_free_then_occupied_and_clamps():
    belief = OccupancyBelief(Grid((0.0, 0.0, 0.0), 1.0, (10, 1, 1)))
    origin = np.array([0.5, 0.5, 0.5])
    end = np.array([[6.5, 0.5, 0.5]])
    assert belief.integrate_points(origin, end, np.array([True])) == 7
    assert belief.known[:7].all() and not belief.known[7:].any()
    np.testing.assert_allclose(belief.prob[:6], 0.4)
    assert belief.prob[6] == pytest.approx(0.7)
    for _ in range(20):
        belief.integrate_points(origin, end, np.array([True]))
    assert belief.prob[0] == pytest.approx(0.12)
    assert belief.prob[6] == pytest.approx(0.97)
    assert belief.occupied.tolist() == [False] * 6 + [True] + [False] * 3


def test_update_once_per_scan_occupied_wins():
    belief = OccupancyBelief(Grid((0.0, 0.0, 0.0), 1.0, (10, 1, 1)))
    origin = np.array([0.5, 0.5, 0.5])
    ends = np.array([[8.5, 0.5, 0.5], [8.6, 0.5, 0.5], [3.5, 0.5, 0.5]])
    belief.integrate_points(origin, ends, np.array([True, True, True]))
    np.testing.assert_allclose(belief.prob[[0, 1, 2, 4, 5, 6, 7]], 0.4)  # one miss each, not two or three
    assert belief.prob[3] == pytest.approx(0.7) and belief.prob[8] == pytest.approx(0.7)
    # a ray without a return frees its whole length, end voxel included
    belief2 = OccupancyBelief(Grid((0.0, 0.0, 0.0), 1.0, (10, 1, 1)))
    belief2.integrate_points(origin, np.array([[4.5, 0.5, 0.5]]), np.array([False]))
    assert belief2.known[:5].all() and np.allclose(belief2.prob[:5], 0.4)


def test_compiled_metric_matches_numpy_reference():
    rng = np.random.default_rng(0)
    grid = Grid((0.0, 0.0, 0.0), 0.1, (16, 16, 16))
    belief = OccupancyBelief(grid)
    prob = rng.choice([0.12, 0.3, 0.5, 0.7, 0.97], size=grid.size, p=[0.5, 0.1, 0.3, 0.05, 0.05])
    belief.set_probabilities(prob, prob != 0.5)
    positions = rng.uniform(0, 1.6, size=(20, 3))
    rotations = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(20)])
    directions = subsample_directions(rng.normal(size=(300, 3)) / 1.7, (300,), (10, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    fast = belief.ig(positions, rotations, directions, max_range=3.0)[:, 1]
    world = np.einsum("vij,rj->vri", rotations, directions).reshape(-1, 3)
    view_of_ray = np.repeat(np.arange(20), len(directions))
    slow = occlusion_aware_numpy(belief.prob, belief.known, positions, world, view_of_ray, 3.0,
                                 grid.lo, grid.voxel_size, grid.shape)
    np.testing.assert_allclose(fast, slow, rtol=1e-4)  # the kernel reads float32 occupancy


def test_subsample_directions_of_a_camera():
    directions = np.arange(120 * 160 * 3, dtype=float).reshape(-1, 3)
    sub = subsample_directions(directions, (120, 160), (24, 18))
    assert sub.shape == (24 * 18, 3)
    assert np.array_equal(sub[0], directions[0]) and np.array_equal(sub[-1], directions[-1])


def test_agrees_with_octomap():
    octomap = pytest.importorskip("octomap")
    from harness.spec.config import DatasetSpec
    from harness.spec.suite import resolve_dataset
    from harness.sensing.instance import render_instance

    dataset = resolve_dataset(DatasetSpec(name="x", world="office_desk", test=1), None)
    instance = render_instance(dataset, 1)
    res = 0.025
    lo = np.floor(np.array(instance.grid.lo) / res) * res  # align to OctoMap's key boundaries
    grid = Grid(tuple(lo), res, tuple(int(n) + 2 for n in instance.grid.shape))
    belief = OccupancyBelief(grid)
    tree = octomap.OcTree(res)
    for node in range(15):
        hit = instance.hit_kind[node] >= 0
        points = instance.hit_points(node)[hit].astype(np.float64)
        belief.integrate_points(instance.positions[node], points, np.ones(len(points), bool))
        tree.insertPointCloud(points, instance.positions[node].astype(np.float64))
    indices = np.flatnonzero(belief.known)
    agree = both = 0
    for centre, index in zip(grid.centres(indices), indices):
        node = tree.search(centre)
        try:
            theirs = tree.isNodeOccupied(node)
        except Exception:  # not in the tree: touched by us only
            continue
        both += 1
        agree += theirs == (belief.prob[index] > 0.5)
    assert both > 0.95 * len(indices)
    assert agree / both >= 0.99


def test_rpg_ig_semantics_by_hand():
    """belief: {semantics: rpg_ig}: unknown while 0.2 <= P <= 0.8 (observed or not), occupied
    above 0.8; average entropy over the rays that end on an occupied voxel; the rear-side
    entropy adds the occupied end voxel's own term. The default semantics on the same grid
    count only never-observed voxels as unknown and stop at P > 0.5."""
    from harness.spec.config import BeliefSpec

    probabilities = [0.1, 0.3, 0.5, 0.6, 0.9, 0.5]
    known = np.array([True, True, False, True, True, False])
    belief = line_belief(probabilities, known)
    belief.spec = BeliefSpec(semantics="rpg_ig")
    m = metrics_of(belief)
    p = np.array(probabilities[:5])
    h = entropy(p)
    visibility = np.concatenate([[1.0], np.cumprod(1 - p)[:-1]])
    assert m["average_entropy"] == pytest.approx(h.sum() / 5)            # the ray ends on the 0.9 voxel
    assert m["occlusion_aware"] == pytest.approx((visibility * h).sum())
    assert m["unobserved_voxel"] == 3                                     # 0.3, 0.5, 0.6
    assert m["unobserved_entropy"] == pytest.approx((visibility * h)[1:4].sum())
    assert m["rear_side_voxel"] == 1
    assert m["rear_side_entropy"] == pytest.approx((visibility * h)[1:5].sum())  # the run plus the end voxel
    default = metrics_of(line_belief(probabilities, known))              # stops at 0.6 (> 0.5)
    assert default["unobserved_voxel"] == 1 and default["rear_side_voxel"] == 1
    assert default["rear_side_entropy"] == pytest.approx((visibility * h)[2])  # the unknown run only
    # a ray that ends on no occupied voxel adds nothing to rpg_ig's average entropy
    free = line_belief([0.1, 0.3, 0.2])
    free.spec = BeliefSpec(semantics="rpg_ig")
    assert metrics_of(free)["average_entropy"] == 0.0
