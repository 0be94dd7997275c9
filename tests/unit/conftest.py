"""Fixtures of the unit tests: ``box_scene``, a ray-cast box scene for the belief tests (no SAPIEN, no detector).

Floor (entity 1), table (2, top at z = 0.5), a cabinet body (3, front face at x = -0.2) and a left-hinged
door (4) on its front, seen by OpenCV pinhole cameras. World z up, metres. A ``FakePredictor`` returns the
door's true mask (from the entity ids) as its detections, so the stage runs end to end without a model.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest

from perception.belief.coverage import TrueJoint
from perception.world.camera import Frame

BOXES = {  # entity: (lo, hi)
    1: ((-5.0, -5.0, -0.01), (5.0, 5.0, 0.0)),
    2: ((-0.5, -0.8, 0.0), (0.5, 0.8, 0.5)),
    3: ((-0.2, -0.3, 0.5), (0.2, 0.3, 1.0)),
    4: ((-0.22, -0.28, 0.52), (-0.2, 0.0, 0.98)),
}
DOOR = 4
DOOR_HINGE = TrueJoint("door", "hinge", "revolute", np.array([0.0, 0.0, 1.0]), np.array([-0.22, -0.28, 0.75]), DOOR)


def look_at_extrinsics(eye, target) -> np.ndarray:
    """(4, 4) world -> OpenCV camera (x right, y down, z forward) for a camera at ``eye`` looking at ``target``."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    rot = np.stack([right, np.cross(forward, right), forward])
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rot, -rot @ eye
    return out


def render(eye, target=(0.0, 0.0, 0.75), size: int = 96, fovy_deg: float = 60.0, boxes=None) -> Frame:
    """Ray-cast ``boxes`` (default ``BOXES``) into a ``Frame`` (depth along the optical axis, entity ids)."""
    boxes = BOXES if boxes is None else boxes
    f = size / 2 / np.tan(np.deg2rad(fovy_deg) / 2)
    k = np.array([[f, 0, size / 2], [0, f, size / 2], [0, 0, 1.0]])
    ext = look_at_extrinsics(eye, target)
    rows, cols = np.mgrid[0:size, 0:size]
    dirs_cam = np.stack([(cols + 0.5 - k[0, 2]) / f, (rows + 0.5 - k[1, 2]) / f, np.ones_like(cols, float)], -1)
    dirs = dirs_cam.reshape(-1, 3) @ ext[:3, :3]  # camera -> world rotation is R^T
    origin = np.asarray(eye, float)
    depth = np.full(len(dirs), np.inf)
    ids = np.zeros(len(dirs), np.int32)
    with np.errstate(divide="ignore", invalid="ignore"):
        for entity, (lo, hi) in boxes.items():
            t1 = (np.asarray(lo) - origin) / dirs
            t2 = (np.asarray(hi) - origin) / dirs
            near = np.nanmax(np.minimum(t1, t2), axis=1)
            far = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (near <= far) & (near > 0) & (near < depth)
            depth[hit], ids[hit] = near[hit], entity
    depth[~np.isfinite(depth)] = 0.0  # t along a direction with z_cam = 1 is the depth itself
    rgb = np.zeros((size, size, 3), np.uint8)
    return Frame(rgb, depth.reshape(size, size).astype(np.float32), ids.reshape(size, size), k, ext)


def two_views(size: int = 96) -> list[Frame]:
    return [render((-1.6, 0.4, 1.3), size=size), render((-1.5, -0.5, 1.1), size=size)]


@dataclass(frozen=True)
class _ModelConfig:
    image_size: int
    in_channels: int = 3
    depth_scale: float = 0.5


@dataclass(frozen=True)
class _Noise:
    score_threshold: float = 0.5


class _Model:
    def __init__(self, size: int):
        self.config = _ModelConfig(size)


class FakePredictor:
    """``Predictor.predict``'s interface: per view and sample, the door's true mask (minus ``empty_views``),
    with a revolute type, an axis ``axis_error_deg`` off the true hinge and origin 5 cm off, camera frame."""

    def __init__(self, frames: list[Frame], empty_views=(), axis_error_deg: float = 30.0):
        self.frames, self.empty_views = frames, set(empty_views)
        self.model, self.noise = _Model(frames[0].depth.shape[0]), _Noise()
        a = np.deg2rad(axis_error_deg)
        self.axis_world = np.array([np.sin(a), 0.0, np.cos(a)])
        self.origin_world = DOOR_HINGE.origin + [0.0, 0.05, 0.0]

    def predict(self, images, n_samples: int, rng: np.random.Generator, depth=None) -> list[list[dict]]:
        out = []
        for v, frame in enumerate(self.frames):
            rot, trans = frame.extrinsics[:3, :3], frame.extrinsics[:3, 3]
            mask = frame.entity_ids == DOOR
            if v in self.empty_views or not mask.any():
                det = {"masks": np.zeros((0, *mask.shape), bool), "scores": np.zeros(0), "labels": np.zeros(0, int),
                       "motion_type": np.zeros(0, int), "type_probs": np.zeros((0, 3)), "axis": np.zeros((0, 3)),
                       "origin": np.zeros((0, 3))}
            else:
                det = {"masks": mask[None], "scores": np.array([0.9]), "labels": np.array([2]),
                       "motion_type": np.array([1]), "type_probs": np.array([[0.1, 0.8, 0.1]]),
                       "axis": (rot @ self.axis_world)[None], "origin": (rot @ self.origin_world + trans)[None]}
            out.append([dict(det) for _ in range(n_samples)])
        return out


@pytest.fixture(scope="session")
def box_scene() -> SimpleNamespace:
    """The box scene: ``boxes``, ``door`` (its entity id), ``door_hinge`` (its TrueJoint), ``render(eye, ...)``,
    ``two_views(size)`` and ``predictor(frames, ...)`` (a ``FakePredictor``)."""
    return SimpleNamespace(boxes=BOXES, door=DOOR, door_hinge=DOOR_HINGE, render=render, two_views=two_views,
                           predictor=FakePredictor)
