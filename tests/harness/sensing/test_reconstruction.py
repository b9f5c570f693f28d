"""The reconstruction measures: Chamfer distance and F-score between observed points and
the target surface, checked against Open3D's point-cloud distance on a hand-made case and
on a rendered world."""

from __future__ import annotations

import numpy as np
import pytest

from harness.sensing.reconstruction import chamfer_and_fscore, observed_points, reconstruction, surface_points


def _open3d(observed: np.ndarray, surface: np.ndarray, threshold: float) -> tuple[float, float]:
    open3d = pytest.importorskip("open3d")

    def cloud(points):
        return open3d.geometry.PointCloud(open3d.utility.Vector3dVector(points))

    to_surface = np.asarray(cloud(observed).compute_point_cloud_distance(cloud(surface)))
    to_observed = np.asarray(cloud(surface).compute_point_cloud_distance(cloud(observed)))
    precision, recall = np.mean(to_surface <= threshold), np.mean(to_observed <= threshold)
    return to_surface.mean() + to_observed.mean(), 2 * precision * recall / (precision + recall)


def test_a_hand_made_case_agrees_with_open3d_and_with_arithmetic():
    # a 5 x 5 surface patch of 0.1 m cells; three of its points seen exactly, one 0.25 m off the patch
    surface = np.array([[x, y, 0.0] for x in np.arange(5) * 0.1 for y in np.arange(5) * 0.1])
    observed = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 0.25]])
    chamfer, fscore = chamfer_and_fscore(observed, surface, 0.15)
    assert (chamfer, fscore) == pytest.approx(_open3d(observed, surface, 0.15), abs=1e-12)
    # by hand: precision 3/4; recall: within 0.15 of the seen row are x <= 0.3, y <= 0.1: 8 of 25
    assert fscore == pytest.approx(2 * 0.75 * 8 / 25 / (0.75 + 8 / 25))
    accuracy = 0.25 / 4
    completeness = np.mean([min(np.linalg.norm(s - o) for o in observed) for s in surface])
    assert chamfer == pytest.approx(accuracy + completeness)
    assert chamfer_and_fscore(observed[:0], surface, 0.1) == (float("inf"), 0.0)


def test_on_a_rendered_world_more_views_reconstruct_better_and_open3d_agrees(tmp_path):
    from harness.spec.config import DatasetSpec
    from harness.spec.suite import resolve_dataset
    from harness.sensing.instance import build_instance

    dataset = resolve_dataset(DatasetSpec(name="desk", world="office_desk", test=1,
                                          pose_graph={"kind": "dome", "n": 12, "radius": 1.3},
                                          sensor={"kind": "depth_camera", "width": 40, "height": 30}), None)
    instance = build_instance(dataset, 11, tmp_path)
    one, all_nodes = reconstruction(instance, [0]), reconstruction(instance, range(12))
    assert all_nodes[0] < one[0] and all_nodes[1] > one[1]  # closer, and a higher F-score
    observed = observed_points(instance, range(12))
    assert len(observed) and np.isfinite(observed).all()
    assert all_nodes == pytest.approx(_open3d(observed, surface_points(instance), instance.grid.voxel_size), abs=1e-9)


def test_the_scores_after_each_step_are_those_of_each_prefix_of_the_nodes(tmp_path):
    """`reconstruction_steps` (incremental) gives, bit for bit, what `reconstruction` gives
    on each prefix of the visited nodes, a revisited node included; the last is the
    episode's."""
    from harness.sensing.instance import build_instance
    from harness.sensing.reconstruction import reconstruction, reconstruction_steps
    from harness.spec.config import DatasetSpec
    from harness.spec.suite import resolve_dataset

    dataset = resolve_dataset(DatasetSpec(name="d", world="office_desk", test=1,
                                          pose_graph={"kind": "dome", "n": 16, "radius": 1.3},
                                          sensor={"kind": "depth_camera", "width": 64, "height": 48}), None)
    instance = build_instance(dataset, 0, tmp_path)
    nodes = [0, 5, 9, 5, 12, 3, 14]
    chamfers, fscores = reconstruction_steps(instance, nodes)
    assert len(chamfers) == len(nodes)
    for k in range(len(nodes)):
        assert (chamfers[k], fscores[k]) == reconstruction(instance, nodes[:k + 1])
    assert chamfers[-1] < chamfers[0] and fscores[-1] > fscores[0]
