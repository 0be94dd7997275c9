"""The observed cloud: V depth views fused into one voxelised world cloud without its supports (floor, table).

Every pixel keeps the index of the fused point it fell into (``pixel_index``), so image-space detection masks
lift to sets of fused points. World frame z up (gravity is known in a robot's base frame), metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from perception.belief.config import BeliefConfig, BeliefError


@dataclass(frozen=True)
class ObservedCloud:
    """The fused cloud of V views.

    points: (N, 3) float64 world, metres. normals: (N, 3) unit surface normals, sign arbitrary (open3d's
    ``estimate_normals`` over ``normal_radius``). pixel_index: (V, H, W) int64 fused point of each pixel, -1
    where the pixel has no depth, lies past ``max_depth`` or on a removed support. visible: (V, N) bool, view v
    has a pixel on point n. camera_centers: (V, 3) world. entity: (N,) int32 the majority SAPIEN entity id
    of each point's pixels (ground truth for evaluation only; -1 when the frames carry none).
    support_heights: world z (metres) of the removed support planes, lowest first.
    """

    points: np.ndarray
    normals: np.ndarray
    pixel_index: np.ndarray
    visible: np.ndarray
    camera_centers: np.ndarray
    entity: np.ndarray
    support_heights: tuple[float, ...]

    @property
    def num_points(self) -> int:
        return len(self.points)


def camera_center(extrinsics: np.ndarray) -> np.ndarray:
    """(3,) world position of the camera of a (4, 4) world -> camera ``extrinsics``."""
    rot, trans = extrinsics[:3, :3], extrinsics[:3, 3]
    return -rot.T @ trans


def _voxelize(points: np.ndarray, entity: np.ndarray, voxel: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean point (M, 3) and majority entity (M,) per occupied voxel, and each input point's voxel (N,).

    Not open3d's ``voxel_down_sample_and_trace``: what is needed is the inverse map (pixel -> voxel), which
    ``np.unique(return_inverse=True)`` gives directly, with no per-voxel index lists to walk."""
    keys = np.floor(points / voxel).astype(np.int64)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    count = np.bincount(inverse)
    mean = np.stack([np.bincount(inverse, weights=points[:, i]) for i in range(3)], axis=1) / count[:, None]
    # Majority entity per voxel: count (voxel, entity) pairs, keep the most frequent pair of each voxel.
    pairs, pair_count = np.unique(np.stack([inverse, entity], axis=1), axis=0, return_counts=True)
    order = np.lexsort((-pair_count, pairs[:, 0]))
    first = np.unique(pairs[order, 0], return_index=True)[1]
    majority = np.full(len(count), -1, np.int32)
    majority[pairs[order[first], 0]] = pairs[order[first], 1]
    return mean, majority, inverse


def estimate_normals(points: np.ndarray, radius: float) -> np.ndarray:
    """(N, 3) unit normals (sign arbitrary) of ``points`` (N, 3), from neighbours within ``radius`` metres."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=30))
    return np.asarray(cloud.normals).copy()


def support_heights(points: np.ndarray, normals: np.ndarray, config: BeliefConfig) -> list[float]:
    """World z (metres) of the support planes under the object, lowest first.

    Horizontal surfaces are peaks of the height histogram of horizontal-normal points (bins of one voxel).
    Going up from the lowest, a surface is a support while at least ``support_overhang`` of its points lie
    outside the xy bounds of everything above it (the floor around the table, the table around the object);
    the first that does not (a shelf board, the object's top) and everything above it belong to the object.

    Why not open3d's ``segment_plane``: its RANSAC draws from a process-global seed (two runs on the same
    cloud give different planes), and the largest plane in view is often the object's front, not the table.
    """
    flat = points[np.abs(normals[:, 2]) >= np.cos(np.deg2rad(config.support_normal_deg))]
    if len(flat) < config.support_min_points:
        return []
    bins = np.floor(flat[:, 2] / config.voxel).astype(np.int64)
    lo = bins.min()
    hist = np.bincount(bins - lo)
    padded = np.r_[0, hist, 0]
    peaks = [i for i in range(len(hist)) if hist[i] >= config.support_min_points
             and hist[i] >= padded[i] and hist[i] >= padded[i + 2]]
    heights: list[float] = []
    for i in peaks:  # ascending height
        near = np.abs(flat[:, 2] - (lo + i + 0.5) * config.voxel) <= config.voxel
        h = float(np.median(flat[near, 2]))
        if heights and h <= heights[-1] + config.support_margin:
            continue
        above = points[points[:, 2] > h + config.support_margin]
        if len(above) < config.support_min_points:
            break
        inliers = flat[np.abs(flat[:, 2] - h) <= config.support_margin]
        lo_xy, hi_xy = above[:, :2].min(0) - config.voxel, above[:, :2].max(0) + config.voxel
        outside = ((inliers[:, :2] < lo_xy) | (inliers[:, :2] > hi_xy)).any(axis=1).mean()
        if outside < config.support_overhang:
            break
        heights.append(h)
    return heights


def _check_not_bare_surface(points: np.ndarray, normals: np.ndarray, config: BeliefConfig) -> None:
    """Raise ``BeliefError`` when what is left is one horizontal surface (an empty table, the bare floor):
    a support only counts as one with an object above it, so without an object it stays in the cloud."""
    flat = np.abs(normals[:, 2]) >= np.cos(np.deg2rad(config.support_normal_deg))
    lo, hi = np.percentile(points[:, 2], [2, 98])
    if flat.mean() >= 0.9 and hi - lo <= 2 * config.support_margin:
        raise BeliefError(f"the fused cloud holds only a horizontal surface at z = {np.median(points[:, 2]):.3f} m "
                          f"({len(points)} points): no object in view")


def fuse_views(depths: np.ndarray, intrinsics: np.ndarray, extrinsics: np.ndarray, config: BeliefConfig,
               entity_ids: np.ndarray | None = None) -> ObservedCloud:
    """Fuse V depth images into an ``ObservedCloud``.

    depths: (V, H, W) float metres along the optical axis, 0 = no return. intrinsics: (V, 3, 3) pixels.
    extrinsics: (V, 4, 4) world -> OpenCV camera. entity_ids: optional (V, H, W) int ground-truth ids.
    Raises ``BeliefError`` for a view without depth points, for a cloud left empty by support removal and for
    one that is a bare horizontal surface (no object in view).
    """
    depths = np.asarray(depths, np.float64)
    if depths.ndim != 3:
        raise BeliefError(f"fuse_views: depths has shape {depths.shape}, expected (V, H, W)")
    v_count, h, w = depths.shape
    rows_all, cols_all, pts_all, view_all = [], [], [], []
    for v in range(v_count):
        rows, cols = np.nonzero((depths[v] > 0) & (depths[v] <= config.max_depth))
        if len(rows) == 0:
            raise BeliefError(f"view {v} has no depth points within max_depth={config.max_depth} m "
                              "(the camera sees nothing: check the view pose)")
        z = depths[v, rows, cols]
        k = intrinsics[v]
        cam = np.stack([(cols + 0.5 - k[0, 2]) * z / k[0, 0], (rows + 0.5 - k[1, 2]) * z / k[1, 1], z], axis=1)
        cam_to_world = np.linalg.inv(extrinsics[v])
        pts_all.append(cam @ cam_to_world[:3, :3].T + cam_to_world[:3, 3])
        rows_all.append(rows)
        cols_all.append(cols)
        view_all.append(np.full(len(rows), v))
    points, rows, cols, views = map(np.concatenate, (pts_all, rows_all, cols_all, view_all))
    ids = (np.asarray(entity_ids)[views, rows, cols].astype(np.int64) if entity_ids is not None
           else np.full(len(points), -1, np.int64))
    voxels, entity, inverse = _voxelize(points, ids, config.voxel)
    normals = estimate_normals(voxels, config.normal_radius)
    heights = support_heights(voxels, normals, config)
    keep = voxels[:, 2] > heights[-1] + config.support_margin if heights else np.ones(len(voxels), bool)
    if not keep.any():
        raise BeliefError(f"the fused cloud of {v_count} views is empty after removing the supports at z = "
                          f"{[round(x, 3) for x in heights]} m (is the object in view?)")
    _check_not_bare_surface(voxels[keep], normals[keep], config)
    new_index = np.where(keep, np.cumsum(keep) - 1, -1)
    pixel_index = np.full((v_count, h, w), -1, np.int64)
    pixel_index[views, rows, cols] = new_index[inverse]
    n = int(keep.sum())
    visible = np.zeros((v_count, n), bool)
    hit = pixel_index.reshape(v_count, -1)
    for v in range(v_count):
        visible[v, hit[v][hit[v] >= 0]] = True
    centers = np.stack([camera_center(np.asarray(e, np.float64)) for e in extrinsics])
    return ObservedCloud(voxels[keep], normals[keep], pixel_index, visible, centers, entity[keep].astype(np.int32),
                         tuple(heights))
