"""Head-camera-like views of the object: pose sampling, RGB, depth, point clouds, link segmentation.

Frames: world is z up; ``Frame.extrinsics`` maps world to the OpenCV camera frame (x right, y down,
z forward, metres); SAPIEN's own camera entity frame is x forward, y left, z up.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien


@dataclass(frozen=True)
class CameraConfig:
    """Image size, optics and the ranges head-camera poses are drawn from."""

    width: int = 128
    """Image width, pixels."""
    height: int = 128
    """Image height, pixels."""
    fovy_deg: float = 60.0
    """Vertical field of view, degrees."""
    near: float = 0.05
    """Near plane, metres."""
    far: float = 10.0
    """Far plane, metres."""
    distance: tuple[float, float] = (1.3, 2.0)
    """Camera-to-object-centre distance, metres (raised where the object would not fit the view)."""
    azimuth_deg: tuple[float, float] = (-45.0, 45.0)
    """Azimuth about world z from the object's front direction, degrees."""
    elevation_deg: tuple[float, float] = (10.0, 40.0)
    """Elevation above the horizontal through the object centre, degrees."""
    target_jitter: float = 0.05
    """Uniform jitter of the look-at point per axis, metres."""


@dataclass
class Frame:
    """One rendered view. Images are (H, W); ``depth`` is metres along the optical axis, 0 = nothing."""

    rgb: np.ndarray
    """(H, W, 3) uint8."""
    depth: np.ndarray
    """(H, W) float32 metres."""
    entity_ids: np.ndarray
    """(H, W) int32 per-entity segmentation ids (see ``CabinetWorld.segmentation_ids``)."""
    intrinsics: np.ndarray
    """(3, 3) float64 pinhole K, pixels."""
    extrinsics: np.ndarray
    """(4, 4) float64 world -> OpenCV camera."""

    def points_camera(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) float32 points in the OpenCV camera frame (metres) and (N, 2) int (row, col) pixels."""
        rows, cols = np.nonzero(self.depth > 0)
        z = self.depth[rows, cols]
        k = self.intrinsics
        x = (cols + 0.5 - k[0, 2]) * z / k[0, 0]
        y = (rows + 0.5 - k[1, 2]) * z / k[1, 1]
        return np.stack([x, y, z], axis=1).astype(np.float32), np.stack([rows, cols], axis=1)

    def points_world(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) float32 points in the world frame (metres) and their (N, 2) pixels."""
        pts, pix = self.points_camera()
        cam_to_world = np.linalg.inv(self.extrinsics)
        return (pts @ cam_to_world[:3, :3].T + cam_to_world[:3, 3]).astype(np.float32), pix


def look_at(eye: np.ndarray, target: np.ndarray) -> sapien.Pose:
    """SAPIEN camera pose (x forward, y left, z up) at ``eye`` (3,) looking at ``target`` (3,), world frame."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    left = np.cross([0.0, 0.0, 1.0], forward)
    left /= np.linalg.norm(left)
    mat = np.eye(4)
    mat[:3, 0], mat[:3, 1], mat[:3, 2], mat[:3, 3] = forward, left, np.cross(forward, left), eye
    return sapien.Pose(mat)


def sample_camera_pose(config: CameraConfig, center: np.ndarray, radius: float, front: np.ndarray,
                       rng: np.random.Generator) -> sapien.Pose:
    """Draw a head-camera pose looking at the object.

    center: (3,) object AABB centre, world; radius: half the AABB diagonal, metres;
    front: (3,) unit world direction the object's front faces (azimuth 0).
    """
    az = np.deg2rad(rng.uniform(*config.azimuth_deg)) + np.arctan2(front[1], front[0])
    el = np.deg2rad(rng.uniform(*config.elevation_deg))
    fit = 1.1 * radius / np.sin(np.deg2rad(config.fovy_deg) / 2)
    dist = max(rng.uniform(*config.distance), fit)
    target = center + rng.uniform(-config.target_jitter, config.target_jitter, size=3)
    eye = target + dist * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return look_at(eye, target)


class HeadCamera:
    """A SAPIEN camera mounted in ``scene``; ``capture`` renders one ``Frame`` at its current pose."""

    def __init__(self, scene: sapien.Scene, config: CameraConfig, name: str = "head"):
        self.scene, self.config = scene, config
        # The shader is process-global and read at camera creation; ManiSkill switches it to "minimal",
        # which has no "Position" texture, so ask for the default one and put the setting back.
        previous = sapien.render.get_camera_shader_dir()
        sapien.render.set_camera_shader_dir("default")
        try:
            self.camera = scene.add_camera(name, config.width, config.height, np.deg2rad(config.fovy_deg),
                                           config.near, config.far)
        finally:
            sapien.render.set_camera_shader_dir(previous)

    def set_pose(self, pose: sapien.Pose) -> None:
        """Place the camera (SAPIEN convention, world frame)."""
        self.camera.entity.set_pose(pose)

    def render_raw(self) -> None:
        """Render and read back colour, position and segmentation (the raw cost the benchmark compares)."""
        self.scene.update_render()
        self.camera.take_picture()
        self._color = self.camera.get_picture("Color")
        self._position = self.camera.get_picture("Position")
        self._seg = self.camera.get_picture("Segmentation")

    def capture(self) -> Frame:
        """Render and return a ``Frame``."""
        self.render_raw()
        rgb = (np.clip(self._color[..., :3], 0, 1) * 255 + 0.5).astype(np.uint8)
        depth = -self._position[..., 2]
        depth[self._position[..., 3] >= 1] = 0.0
        return Frame(rgb, depth.astype(np.float32), self._seg[..., 1].astype(np.int32),
                     self.camera.get_intrinsic_matrix().astype(np.float64), self.extrinsics())

    def extrinsics(self) -> np.ndarray:
        """(4, 4) world -> OpenCV camera transform."""
        out = np.eye(4)
        out[:3, :] = self.camera.get_extrinsic_matrix()
        return out
