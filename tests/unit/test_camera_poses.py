"""``sample_camera_poses`` (one vectorised call per joint configuration) gives bit for bit the poses of the
one-pose-at-a-time code the shards were written with, and leaves the generator where it left it."""
from __future__ import annotations

import types

import numpy as np
import pytest

camera = pytest.importorskip("perception.world.camera")


def _one_by_one(config, center, radius, front, rng) -> np.ndarray:
    """The (4, 4) matrix of the original ``sample_camera_pose`` + ``look_at``."""
    az = np.deg2rad(rng.uniform(*config.azimuth_deg)) + np.arctan2(front[1], front[0])
    el = np.deg2rad(rng.uniform(*config.elevation_deg))
    fit = 1.1 * radius / np.sin(np.deg2rad(config.fovy_deg) / 2)
    dist = max(rng.uniform(*config.distance), fit)
    target = center + rng.uniform(-config.target_jitter, config.target_jitter, size=3)
    eye = target + dist * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    forward = (target - eye) / np.linalg.norm(target - eye)
    left = np.cross([0.0, 0.0, 1.0], forward)
    left /= np.linalg.norm(left)
    mat = np.eye(4)
    mat[:3, 0], mat[:3, 1], mat[:3, 2], mat[:3, 3] = forward, left, np.cross(forward, left), eye
    return mat


def test_vectorised_poses_equal_one_by_one(monkeypatch):
    matrices = []
    monkeypatch.setattr(camera, "sapien", types.SimpleNamespace(Pose=lambda m: matrices.append(np.array(m))))
    config = camera.CameraConfig()
    for seed in range(50):
        r = np.random.default_rng(seed)
        center, radius, front = r.normal(size=3), float(r.uniform(0.2, 1.5)), r.normal(size=3)
        front /= np.linalg.norm(front)
        count = int(r.integers(1, 12))
        one, many = np.random.default_rng(seed + 100), np.random.default_rng(seed + 100)
        expected = [_one_by_one(config, center, radius, front, one) for _ in range(count)]
        matrices.clear()
        camera.sample_camera_poses(config, center, radius, front, many, count)
        assert len(matrices) == count and all(np.array_equal(a, b) for a, b in zip(expected, matrices))
        assert one.random() == many.random()
        matrices.clear()
        camera.sample_camera_pose(config, center, radius, front, np.random.default_rng(seed + 100))
        assert np.array_equal(matrices[0], expected[0])
