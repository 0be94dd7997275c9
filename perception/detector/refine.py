"""Depth refinement of the motion head's joint axes and hinge origins.

Cabinet parts are boxes and panels: a drawer slides along one of its box's edges (the front's normal), a
door turns about one of its panel's edges. The head regresses a 3-D axis from an image and is off by tens
of degrees; the depth image pins the part's box frame to a degree. So each detection's masked depth
points give a frame: the dominant plane (RANSAC) with its normal, and the two edge directions of that
plane's minimum-area rectangle. The head's axis is replaced by the frame direction nearest to it (keeping
its sign): any of the three for a prismatic part (an open drawer's dominant plane may be its side), the two
in-plane edges for a revolute one (a panel never turns about its own normal). A revolute origin is moved
to the nearer of the two rectangle edges parallel to the chosen axis (a hinge is an edge of its panel).

Every random draw (RANSAC's point triples) comes from a generator seeded by ``RefineConfig.seed`` and
the detection's index, so refinement is a pure function of its inputs.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.detector.config import MOTION_TYPES
from perception.detector.dataset import back_project

PRISMATIC, REVOLUTE = MOTION_TYPES.index("prismatic"), MOTION_TYPES.index("revolute")


@dataclass(frozen=True)
class RefineConfig:
    """Depth refinement of predicted axes and origins (``refine_detections``)."""

    enabled: bool = True
    """False: the head's axes and origins as they are."""
    inlier_distance: float = 0.005
    """RANSAC plane inlier distance, metres (~1/3 of a pixel's footprint at 2 m with the 128 px head camera)."""
    iterations: int = 64
    """RANSAC point triples tried per detection."""
    min_points: int = 12
    """Detections with fewer valid depth points keep the head's outputs."""
    max_depth: float = 4.0
    """Mask pixels farther than this (metres) are not part points (mask leaking onto the floor/horizon)."""
    seed: int = 0
    """Seeds each detection's RANSAC generator (with the detection's index)."""


@dataclass(frozen=True)
class PartFrame:
    """A part's dominant plane: ``center`` (3,), unit ``normal`` and rectangle ``edges`` (2, 3), and the
    rectangle's half-sizes along each edge (2,), metres, camera frame."""

    center: np.ndarray
    normal: np.ndarray
    edges: np.ndarray
    half_sizes: np.ndarray


def _plane_inliers(points: np.ndarray, cfg: RefineConfig, rng: np.random.Generator) -> np.ndarray:
    """Boolean mask of the points on the plane with the most inliers among ``cfg.iterations`` triples."""
    best, best_count = None, -1
    triples = rng.integers(0, len(points), size=(cfg.iterations, 3))
    for a, b, c in triples:
        n = np.cross(points[b] - points[a], points[c] - points[a])
        norm = np.linalg.norm(n)
        if norm < 1e-9:
            continue
        inliers = np.abs((points - points[a]) @ (n / norm)) < cfg.inlier_distance
        count = int(inliers.sum())
        if count > best_count:
            best, best_count = inliers, count
    return best if best is not None else np.ones(len(points), dtype=bool)


def part_frame(points: np.ndarray, cfg: RefineConfig, rng: np.random.Generator) -> PartFrame | None:
    """The dominant plane's frame of (N, 3) part points, or None with fewer than ``cfg.min_points``."""
    points = points[np.isfinite(points).all(1) & (points[:, 2] > 0) & (points[:, 2] < cfg.max_depth)]
    if len(points) < cfg.min_points:
        return None
    plane = points[_plane_inliers(points, cfg, rng)]
    if len(plane) < 3:
        return None
    mean = plane.mean(0)
    _, _, vt = np.linalg.svd(plane - mean, full_matrices=False)
    normal, u, v = vt[2], vt[0], vt[1]
    uv = np.stack([(plane - mean) @ u, (plane - mean) @ v], axis=1).astype(np.float32)
    (cu, cv), (w, h), angle = cv2.minAreaRect(uv)
    a = np.deg2rad(angle)
    e1 = np.cos(a) * u + np.sin(a) * v
    e2 = -np.sin(a) * u + np.cos(a) * v
    center = mean + cu * u + cv * v
    return PartFrame(center, normal, np.stack([e1, e2]), np.array([w / 2, h / 2]))


def refine_joint(motion_type: int, axis: np.ndarray, origin: np.ndarray, frame: PartFrame) -> tuple[np.ndarray, np.ndarray]:
    """(axis, origin) snapped to ``frame`` as the module docstring says; a fixed part is left as it is."""
    if motion_type not in (PRISMATIC, REVOLUTE):
        return axis, origin
    candidates = [frame.edges[0], frame.edges[1]] + ([frame.normal] if motion_type == PRISMATIC else [])
    cos = np.array([float(c @ axis) for c in candidates])
    best = int(np.argmax(np.abs(cos)))
    new_axis = candidates[best] * (1.0 if cos[best] >= 0 else -1.0)
    if motion_type != REVOLUTE:
        return new_axis, origin
    other = 1 - best  # the in-plane edge perpendicular to the axis
    lines = [frame.center + s * frame.half_sizes[other] * frame.edges[other] for s in (1.0, -1.0)]
    dist = [np.linalg.norm((origin - p) - ((origin - p) @ new_axis) * new_axis) for p in lines]
    p = lines[int(np.argmin(dist))]
    return new_axis, p + ((origin - p) @ new_axis) * new_axis


def refine_detections(det: dict, depth: np.ndarray, intrinsics: np.ndarray, cfg: RefineConfig = RefineConfig()) -> dict:
    """One image's plain detections (``predict.detections_to_numpy``) with refined ``axis`` / ``origin``;
    the head's outputs are kept as ``axis_head`` / ``origin_head``."""
    out = dict(det)
    out["axis_head"], out["origin_head"] = det["axis"], det["origin"]
    if not cfg.enabled or len(det["masks"]) == 0:
        return out
    axes, origins = det["axis"].copy(), det["origin"].copy()
    for i, mask in enumerate(det["masks"]):
        rows, cols = np.nonzero(mask)
        points = back_project(depth, rows, cols, np.asarray(intrinsics))
        frame = part_frame(points, cfg, np.random.default_rng([cfg.seed, i]))
        if frame is not None:
            axes[i], origins[i] = refine_joint(int(det["motion_type"][i]), axes[i], origins[i], frame)
    out["axis"], out["origin"] = axes, origins
    return out
