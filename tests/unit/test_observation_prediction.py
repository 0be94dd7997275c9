"""Prediction on synthetic geometry: joint displacements, z-buffer visibility, shared segments."""
from __future__ import annotations

import numpy as np
import pytest

from perception.observation.prediction import JointHypothesis, LinkHypothesis, predict_after_points, predicted_scene
from perception.observation.visibility import PinholeCamera, seen_before_mask, visible_mask


def _camera(size: int = 64) -> PinholeCamera:
    """Looking down world +z from the origin (OpenCV frame = world frame)."""
    k = np.array([[size, 0, size / 2], [0, size, size / 2], [0, 0, 1.0]])
    return PinholeCamera(k, np.eye(4), size, size)


def _grid(z: float, half: float, n: int) -> np.ndarray:
    a = np.linspace(-half, half, n)
    x, y = np.meshgrid(a, a)
    return np.stack([x.ravel(), y.ravel(), np.full(x.size, z)], axis=1)


def test_prismatic_and_revolute_displacements():
    slide = JointHypothesis("prismatic", [0, 0, 2.0], [1, 1, 1], lower=0.0, upper=0.1, current=0.05)
    assert np.allclose(slide.displacement(0.1)[:3, 3], [0, 0, 0.1])
    assert np.isclose(slide.clipped_motion(0.2), 0.05)  # stops at the upper limit
    hinge = JointHypothesis("revolute", [0, 0, 1.0], [1.0, 0, 0])
    t = hinge.displacement(np.pi / 2)
    assert np.allclose(t[:3, :3] @ [2.0, 0, 0] + t[:3, 3], [1.0, 1.0, 0])  # rotates about the offset axis
    assert np.allclose(t[:3, :3] @ [1.0, 0, 5.0] + t[:3, 3], [1.0, 0, 5.0])  # points on the axis stay
    with pytest.raises(ValueError, match="type"):
        JointHypothesis("screw", [0, 0, 1.0], [0, 0, 0])


def test_points_behind_a_nearer_surface_are_not_visible():
    camera = _camera()
    near, far = _grid(1.0, 0.2, 40), _grid(2.0, 0.8, 80)
    seen = visible_mask(np.concatenate([near, far]), camera)
    assert seen[: len(near)].all()
    far_seen = seen[len(near):]
    radius = np.abs(far[:, :2]).max(axis=1)
    assert not far_seen[radius < 0.38].any()  # the near square (half 0.2 at 1 m) shadows half 0.4 at 2 m
    assert far_seen[(radius > 0.45) & (radius < 0.9)].all()


def test_moving_a_part_behind_the_body_hides_it_and_exposed_points_are_flagged():
    camera = _camera()
    body, part = _grid(1.5, 0.6, 60), _grid(1.0, 0.2, 30)
    before = np.concatenate([body, part])
    mask = np.r_[np.zeros(len(body), bool), np.ones(len(part), bool)]
    push = LinkHypothesis(mask, JointHypothesis("prismatic", [0, 0, 1.0], [0, 0, 0], -1.0, 1.0))
    predicted, keep = predict_after_points(before, push, 1.0, camera)  # pushed 0.5 m behind the body
    assert not np.isin(np.nonzero(mask)[0], keep).any()
    # The body behind the part's old place was hidden before: seen_before_mask flags it as newly exposed.
    before_depth = np.zeros((camera.height, camera.width))
    rows, cols, z = camera.project(before)
    for r, c, d in sorted(zip(rows, cols, z), key=lambda x: -x[2]):
        before_depth[r, c] = d
    exposed = seen_before_mask(body, camera, before_depth)
    shadow = np.abs(body[:, :2]).max(axis=1) < 0.15
    assert not exposed[shadow].any() and exposed[np.abs(body[:, :2]).max(axis=1) > 0.4].all()


def test_predicted_scene_shares_identical_visible_segments():
    camera = _camera()
    body, part = _grid(1.5, 0.6, 40), _grid(1.0, 0.1, 10) + [0.3, 0.3, 0.0]
    before = np.concatenate([body, part])
    mask = np.r_[np.zeros(len(body), bool), np.ones(len(part), bool)]
    joint = JointHypothesis("prismatic", [1.0, 0, 0], [0, 0, 0], -1.0, 1.0)
    amounts = np.array([0.0, 0.01, 0.02])
    scene = predicted_scene(before, [LinkHypothesis(mask, joint)] * 3, amounts, camera)
    assert len(scene.segments) <= 4 and scene.num_particles == 3
    for p, a in enumerate(amounts):
        expected, _ = predict_after_points(before, LinkHypothesis(mask, joint), a, camera)
        got = scene.particle_cloud(p)
        assert len(got) == len(expected)
        assert np.allclose(np.sort(got, axis=0), np.sort(expected, axis=0))
