"""Which points a pinhole camera sees: a z-buffer built from the points themselves.

Used to predict the after-action view from the before-action cloud: points moved behind another surface
(a rail, the cabinet frame, a door swung in front) are dropped, as the real camera would not see them.
Frames: ``extrinsics`` maps world to the OpenCV camera frame (x right, y down, z forward), metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import minimum_filter


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics (3, 3) pixels, extrinsics (4, 4) world -> OpenCV camera, image ``width`` x ``height``."""

    intrinsics: np.ndarray
    extrinsics: np.ndarray
    width: int
    height: int

    @classmethod
    def from_frame(cls, frame) -> "PinholeCamera":
        """From any object with ``intrinsics``, ``extrinsics`` and an (H, W) ``depth`` (e.g. a world ``Frame``)."""
        height, width = frame.depth.shape
        return cls(np.asarray(frame.intrinsics, float), np.asarray(frame.extrinsics, float), int(width), int(height))

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N, 3) world points -> integer pixel rows (N,), cols (N,) and depth z (N,) metres along the axis."""
        cam = points @ self.extrinsics[:3, :3].T + self.extrinsics[:3, 3]
        z = cam[:, 2]
        safe = np.where(z > 1e-9, z, np.inf)
        k = self.intrinsics
        # Frame.points_camera back-projects pixel centres (col + 0.5); floor inverts that exactly.
        cols = np.floor(cam[:, 0] * k[0, 0] / safe + k[0, 2]).astype(np.int64)
        rows = np.floor(cam[:, 1] * k[1, 1] / safe + k[1, 2]).astype(np.int64)
        return rows, cols, z


@dataclass(frozen=True)
class VisibilityConfig:
    """How the z-buffer test decides a point is seen."""

    splat_radius: int = 1
    """Each point covers (2 r + 1)^2 pixels in the z-buffer, closing the holes a moved, re-sampled surface
    leaves (otherwise hidden points show through them)."""
    depth_tolerance: float = 0.01
    """A point is visible if it lies at most this far (metres) behind the z-buffer depth..."""
    footprint_tolerance: float = 3.0
    """... plus this many pixel footprints (z / f metres), so a surface seen at a grazing angle, whose depth
    changes by several centimetres across the splat, does not hide itself."""


def zbuffer(points: np.ndarray, camera: PinholeCamera, splat_radius: int = 1) -> np.ndarray:
    """(H, W) nearest depth (metres along the axis) of ``points`` (N, 3) world per pixel, each point covering
    (2 r + 1)^2 pixels; inf where no point projects."""
    rows, cols, z = camera.project(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    inside = (z > 1e-6) & (rows >= 0) & (rows < camera.height) & (cols >= 0) & (cols < camera.width)
    zbuf = np.full(camera.height * camera.width, np.inf)
    np.minimum.at(zbuf, rows[inside] * camera.width + cols[inside], z[inside])
    zbuf = zbuf.reshape(camera.height, camera.width)
    if splat_radius > 0:
        zbuf = minimum_filter(zbuf, size=2 * splat_radius + 1, mode="constant", cval=np.inf)
    return zbuf


def in_front(points: np.ndarray, zbuf: np.ndarray, camera: PinholeCamera,
             config: VisibilityConfig = VisibilityConfig()) -> np.ndarray:
    """(N,) bool: ``points`` (N, 3) world inside the image, in front of the camera and not behind ``zbuf``
    (within the configured tolerances)."""
    rows, cols, z = camera.project(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    inside = (z > 1e-6) & (rows >= 0) & (rows < camera.height) & (cols >= 0) & (cols < camera.width)
    out = np.zeros(len(z), bool)
    tolerance = config.depth_tolerance + config.footprint_tolerance * z[inside] / float(camera.intrinsics[0, 0])
    out[inside] = z[inside] <= zbuf[rows[inside], cols[inside]] + tolerance
    return out


def visible_mask(points: np.ndarray, camera: PinholeCamera, config: VisibilityConfig = VisibilityConfig(),
                 occluders: np.ndarray | None = None) -> np.ndarray:
    """(N,) bool: which of ``points`` (N, 3) world lie in the image, in front of the camera, and not behind
    the z-buffer of ``points`` together with ``occluders`` (M, 3) world."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    every = points if occluders is None or len(occluders) == 0 else np.concatenate([points, occluders])
    return in_front(points, zbuffer(every, camera, config.splat_radius), camera, config)


def moved_visible_mask(points: np.ndarray, moved: np.ndarray, camera: PinholeCamera,
                       config: VisibilityConfig = VisibilityConfig(),
                       before_depth: np.ndarray | None = None) -> np.ndarray:
    """(N,) bool visibility after some of ``points`` (N, 3) world moved (``moved`` (N,) bool).

    An unmoved point is seen if the camera saw it before (not behind ``before_depth`` (H, W), the camera's
    depth image before the motion; without it every unmoved point counts as seen before, right for a
    cloud from this camera alone) and no moved point now lies in front of it; a moved point is seen unless
    a seen point lies in front of it. Unmoved points never hide each other, so a sparse (voxelised) cloud
    does not hide its own grazing surfaces, and points fused from other views stay out of this one.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    moved = np.asarray(moved, bool)
    out = np.ones(len(points), bool)
    if before_depth is not None:
        out[~moved] = seen_before_mask(points[~moved], camera, before_depth, config)
    if not moved.any():
        return out
    still = ~moved & out
    if still.any():
        out[still] = in_front(points[still], zbuffer(points[moved], camera, config.splat_radius), camera, config)
    seen = np.nonzero(~moved & out)[0]
    every = np.concatenate([points[seen], points[moved]])
    out[moved] = in_front(points[moved], zbuffer(every, camera, config.splat_radius), camera, config)
    return out


def seen_before_mask(points: np.ndarray, camera: PinholeCamera, before_depth: np.ndarray,
                     config: VisibilityConfig = VisibilityConfig()) -> np.ndarray:
    """(N,) bool: which after-view ``points`` (N, 3) world were not hidden in the before view.

    before_depth: (H, W) metres along the axis, 0 = nothing (a ``Frame.depth``) from the same camera. A
    point behind what the before view saw at its pixel (the cabinet's inside behind a closed door) is a
    newly exposed surface that no before-view prediction can contain; dropping such points from the
    observed cloud keeps the comparison to "points visible in both views", the same for every particle.
    """
    rows, cols, z = camera.project(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    inside = (z > 1e-6) & (rows >= 0) & (rows < camera.height) & (cols >= 0) & (cols < camera.width)
    depth = np.where(before_depth > 0, before_depth, np.inf)
    if config.splat_radius > 0:  # max over the splat: a point at a silhouette is not called hidden
        depth = -minimum_filter(-depth, size=2 * config.splat_radius + 1, mode="nearest")
    out = np.zeros(len(z), bool)
    tolerance = config.depth_tolerance + config.footprint_tolerance * z[inside] / float(camera.intrinsics[0, 0])
    out[inside] = z[inside] <= depth[rows[inside], cols[inside]] + tolerance
    return out
