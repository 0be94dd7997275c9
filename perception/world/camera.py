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
    return look_at_many(np.asarray(eye, float)[None], np.asarray(target, float)[None])[0]


def look_at_many(eyes: np.ndarray, targets: np.ndarray) -> list[sapien.Pose]:
    """``look_at`` of each row of ``eyes`` and ``targets`` (N, 3), with the arithmetic on (N, 3) arrays. The
    norms stay per row (``np.linalg.norm`` of a vector is a BLAS dot, which an axis reduction would not
    reproduce bit for bit)."""
    diff = targets - eyes
    forward = diff / np.array([np.linalg.norm(d) for d in diff])[:, None]
    left = np.cross([0.0, 0.0, 1.0], forward)
    left /= np.array([np.linalg.norm(v) for v in left])[:, None]
    mats = np.zeros((len(eyes), 4, 4))
    mats[:, :3, 0], mats[:, :3, 1], mats[:, :3, 2], mats[:, :3, 3] = forward, left, np.cross(forward, left), eyes
    mats[:, 3, 3] = 1.0
    return [sapien.Pose(m) for m in mats]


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


def sample_camera_poses(config: CameraConfig, center: np.ndarray, radius: float, front: np.ndarray,
                        rng: np.random.Generator, count: int) -> list[sapien.Pose]:
    """``count`` calls of ``sample_camera_pose`` at once: the same random draws (six per pose, in the same
    order) and bit-identical poses, with the arithmetic done on (count,) arrays."""
    u = rng.random((count, 6))  # Generator.uniform(lo, hi) is lo + (hi - lo) * random(), draw for draw
    (a0, a1), (e0, e1), (d0, d1) = config.azimuth_deg, config.elevation_deg, config.distance
    jitter = config.target_jitter
    az = np.deg2rad(a0 + (a1 - a0) * u[:, 0]) + np.arctan2(front[1], front[0])
    el = np.deg2rad(e0 + (e1 - e0) * u[:, 1])
    fit = 1.1 * radius / np.sin(np.deg2rad(config.fovy_deg) / 2)
    dist = np.maximum(d0 + (d1 - d0) * u[:, 2], fit)
    target = center + (-jitter + (jitter - -jitter) * u[:, 3:])
    eye = target + dist[:, None] * np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
    return look_at_many(eye, target)


class HeadCamera:
    """A SAPIEN camera mounted in ``scene``; ``capture`` renders one ``Frame`` at its current pose."""

    def __init__(self, scene: sapien.Scene, config: CameraConfig, name: str = "head"):
        self.scene, self.config = scene, config
        # The shader and the picture formats are process-global and read at camera creation; ManiSkill switches
        # them to "minimal" (no "Position" texture, 8-bit colour), so ask for the default ones and put the
        # shader back (SAPIEN has no getter for the formats; ManiSkill sets its own for each camera it makes).
        previous = sapien.render.get_camera_shader_dir()
        sapien.render.set_camera_shader_dir("default")
        for texture in ("Color", "ColorRaw", "PositionSegmentation"):
            sapien.render.set_picture_format(texture, "r32g32b32a32sfloat")
        try:
            self.camera = scene.add_camera(name, config.width, config.height, np.deg2rad(config.fovy_deg),
                                           config.near, config.far)
        finally:
            sapien.render.set_camera_shader_dir(previous)

    def set_pose(self, pose: sapien.Pose) -> None:
        """Place the camera (SAPIEN convention, world frame)."""
        self.camera.entity.set_pose(pose)

    def submit(self) -> None:
        """Start rendering the current pose; returns before the picture is done (``download`` waits), so the
        caller can work while it renders."""
        self.scene.update_render()
        self.camera.take_picture()

    def _read_pictures(self) -> None:
        self._color = self.camera.get_picture("Color")
        self._position = self.camera.get_picture("Position")
        self._seg = self.camera.get_picture("Segmentation")

    def render_raw(self) -> None:
        """Render and read back colour, position and segmentation (the raw cost the benchmark compares)."""
        self.submit()
        self._read_pictures()

    def download(self) -> "Pictures":
        """Wait for the picture ``submit`` started and return it with K and the extrinsics of this pose
        (read now: the camera may be moved before the pictures are converted)."""
        self._read_pictures()
        return Pictures(self._color, self._position, self._seg, self.camera.get_intrinsic_matrix(), self.extrinsics())

    def capture(self) -> Frame:
        """Render and return a ``Frame``."""
        self.submit()
        return self.download().frame()

    def extrinsics(self) -> np.ndarray:
        """(4, 4) world -> OpenCV camera transform."""
        out = np.eye(4)
        out[:3, :] = self.camera.get_extrinsic_matrix()
        return out


@dataclass
class Pictures:
    """SAPIEN's raw readback of one render: (H, W, 4) float32 ``color`` and ``position`` (camera frame, w >= 1
    where nothing was hit), (H, W, 4) uint32 ``segmentation``, and the camera's K (3, 3) and extrinsics (4, 4)."""

    color: np.ndarray
    position: np.ndarray
    segmentation: np.ndarray
    intrinsics: np.ndarray
    extrinsics: np.ndarray

    def frame(self, rgb: np.ndarray | None = None, depth: np.ndarray | None = None) -> Frame:
        """The ``Frame``; ``rgb`` (H, W, 3) uint8 and ``depth`` (H, W) float32, if given, are filled and used
        (e.g. rows of a shard's arrays, so nothing is copied again)."""
        scaled = np.clip(self.color[..., :3], 0, 1)
        scaled *= 255
        scaled += 0.5
        if rgb is None:
            rgb = scaled.astype(np.uint8)
        else:
            np.copyto(rgb, scaled, casting="unsafe")
        depth = np.empty(self.position.shape[:2], np.float32) if depth is None else depth
        np.negative(self.position[..., 2], out=depth)
        depth[self.position[..., 3] >= 1] = 0.0
        ids = self.segmentation[..., 1]  # uint32: reinterpreting it is what astype(int32) computes, uncopied
        ids = ids.view(np.int32) if ids.dtype == np.uint32 else ids.astype(np.int32)
        return Frame(rgb, depth, ids, self.intrinsics.astype(np.float64), self.extrinsics)
