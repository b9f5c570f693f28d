"""Rendered depth agrees with PyBullet ray tests; the laser batches past the 16,383-ray limit."""

import numpy as np

from harness.contracts.scene import Body, Scene
from harness.sensing.bullet import BulletScene
from harness.sensing.posegraph import look_at
from harness.sensing.sensors import DepthCamera, PlanarLaser, ray_test


def _scene():
    bodies = (Body("box", (0.6, 0.4, 0.5), (0.0, 0.0, 0.25), 0.3, role="target"),
              Body("cylinder", (0.15, 0.8), (0.5, -0.4, 0.4), role="target"),
              Body("sphere", (0.2,), (-0.5, 0.4, 0.3), role="clutter"),
              Body("box", (3.0, 3.0, 0.02), (0.0, 0.0, -0.01), role="support"))
    return Scene(bodies, (-1.5, -1.5, -0.1), (1.5, 1.5, 1.5))


def test_depth_matches_ray_tests_at_2m():
    camera = DepthCamera(width=160, height=120, fov=60, near=0.05, far=6.0)
    eyes = [np.array([2.0, 0.3, 0.8]), np.array([-1.2, -1.5, 1.0]), np.array([0.2, 2.0, 1.4])]
    scene = _scene()
    with BulletScene(scene) as bscene:
        errors = []
        for eye in eyes:
            rotation = look_at(eye, np.array([0.0, 0.0, 0.3]))
            ranges, ids = camera.render(scene, eye[None], rotation[None])
            hit = ids[0] >= 0
            dirs = camera.directions[hit] @ rotation.T
            fractions, ray_ids = ray_test(bscene.client, np.repeat(eye[None], hit.sum(), 0), eye + dirs * 6.0)
            agree = bscene.body_index(ray_ids) == ids[0][hit]
            assert agree.mean() > 0.97  # same body on nearly every pixel (edges differ)
            errors.append(np.abs(fractions[agree] * 6.0 - ranges[0][hit][agree]))
        errors = np.concatenate(errors)
        assert len(errors) > 5000
        assert np.median(errors) < 0.005
        assert np.percentile(errors, 90) < 0.02


def test_depth_image_is_axis_depth():
    camera = DepthCamera(width=40, height=30, fov=50, far=5.0)
    # a wall facing the camera: axis depth is constant across the image, range is not
    wall = Scene((Body("box", (0.1, 6.0, 6.0), (0.0, 0.0, 0.0), role="target"),), (-3, -3, -3), (3, 3, 3))
    eye = np.array([2.05, 0.0, 0.0])
    ranges, ids = camera.render(wall, eye[None], look_at(eye, np.zeros(3))[None])
    depth = camera.depth_image(ranges[0])
    assert np.all(ids >= 0)
    np.testing.assert_allclose(depth, 2.0, atol=0.003)
    assert ranges.max() > 2.1


def test_laser_batches_beyond_ray_limit():
    laser = PlanarLaser(n_rays=20_000, fov=360, max_range=5.0)
    ring = Scene((Body("cylinder", (0.3, 2.0), (0.0, 0.0, 1.0), role="target"),), (-3, -3, 0), (3, 3, 2))
    eye = np.array([2.0, 0.0, 1.0])
    ranges, ids = laser.render(ring, eye[None], look_at(eye, np.array([0.0, 0.0, 1.0]))[None])
    assert ranges.shape == (1, 20_000)
    hits = ids[0] >= 0
    # the cylinder subtends 2 * asin(0.3 / 2) of the circle
    expected = 2 * np.arcsin(0.3 / 2.0) / (2 * np.pi)
    assert abs(hits.mean() - expected) < 0.005
    assert np.all(ranges[0][~hits] == 5.0)
    # nearest point 2 - 0.3 = 1.7 m ahead, tangent points sqrt(2^2 - 0.3^2) = 1.98 m away
    assert abs(ranges[0][hits].min() - 1.7) < 0.01
    assert np.all(ranges[0][hits] < np.sqrt(4 - 0.09) + 0.01)


def test_a_client_handed_back_is_emptied_and_renders_the_next_scene_alone():
    """A scene's client, emptied when the scene closes, is the next scene's: that scene
    renders exactly as in a fresh client (no body of the first left behind), and the
    first scene rendered again gives the same depth as the first time."""
    from harness.sensing import bullet

    camera = DepthCamera(width=40, height=30, fov=60, near=0.05, far=6.0)
    eye = np.array([2.0, 0.3, 0.8])
    rotation = look_at(eye, np.array([0.0, 0.0, 0.3]))[None]
    first = _scene()
    other = Scene((Body("sphere", (0.3,), (1.0, 0.2, 0.5), role="target"),), (-1.5, -1.5, -0.1), (1.5, 1.5, 1.5))
    before = camera.render(first, eye[None], rotation)
    bullet._IDLE.clear()
    with BulletScene(first) as scene:
        kept = scene.client
    assert bullet._IDLE == [kept]
    with BulletScene(other) as scene:
        assert scene.client is kept and scene.client.getNumBodies() == 1
    alone = camera.render(other, eye[None], rotation)
    bullet._IDLE.clear()
    assert all(np.array_equal(a, b) for a, b in zip(alone, camera.render(other, eye[None], rotation)))
    again = camera.render(first, eye[None], rotation)
    assert all(np.array_equal(a, b) for a, b in zip(before, again))
