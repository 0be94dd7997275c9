"""Depth refinement of the motion head's joint axes and hinge origins.

Cabinet parts are boxes and panels: a drawer slides along one of its box's edges (the front's normal), a
door turns about one of its panel's edges. The head regresses a 3-D axis from an image and is off by tens
of degrees; the depth image pins the part's box frame to a degree. So each detection's masked depth
points give a frame: the dominant plane (RANSAC) with its normal, and the two edge directions of that
plane's minimum-area rectangle. The head's axis is replaced by the frame direction nearest to it (keeping
its sign): any of the three for a prismatic part (an open drawer's dominant plane may be its side), the two
in-plane edges for a revolute one (a panel never turns about its own normal). A revolute origin is moved
to the nearer of the two rectangle edges parallel to the chosen axis (a hinge is an edge of its panel).

Which in-plane edge a door turns about is what the head gets wrong most (a closed panel looks the same
either way), but a handle tells: it stands off the panel by its free edge, away from the hinge. So where
the mask has a handle (``RefineConfig.handle_*``: inside the rectangle, points 1-6 cm in front of the
plane, or, optionally, pixels whose colour differs from the panel's) well off the rectangle's centre
along one edge, a revolute part's hinge is the rectangle side on the other side of the centre, whatever
the head says (how often it fires and is right: ``benchmarks/studies/detector_handle_hinge.py``, docs/results.md).

Every random draw (RANSAC's point triples) comes from a generator seeded by ``RefineConfig.seed`` and
the detection's index, so refinement is a pure function of its inputs.
"""
from __future__ import annotations

import dataclasses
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
    handle_hinge: bool = True
    """Revolute parts: take the hinge side from a handle found in the depth (module docstring)."""
    handle_offset: tuple[float, float] = (0.01, 0.06)
    """Distances in front of the panel's plane, metres, of the points taken as a handle."""
    handle_inside: float = 0.8
    """Handle points must project inside the rectangle shrunk to this fraction: not its rim (an open door's edge
    faces, a real panel's bevel), where the rule misfires (docs/results.md)."""
    handle_color: float = 0.0
    """Given the RGB, pixels inside the rectangle whose colour differs from the panel's median by more than this
    (largest channel difference, colours in [0, 1]) are handle points too (a recessed pull is flush); 0: depth
    only, the default: the colour cue fires more often on ground-truth masks but lowered MA on the detector's
    own (docs/results.md)."""
    handle_min_points: int = 2
    """Fewer handle points: no handle (the head decides)."""
    handle_off_centre: float = 0.5
    """The handle's centroid must lie this far from the rectangle's centre along an edge, in half-sizes
    (a door's handle sits at 0.64-0.8, a centred one says nothing)."""


@dataclass(frozen=True)
class PartFrame:
    """A part's dominant plane: ``center`` (3,), unit ``normal`` and rectangle ``edges`` (2, 3), and the
    rectangle's half-sizes along each edge (2,), metres, camera frame; ``handle`` (2,), the centroid of the
    points standing off the plane toward the camera along each edge in half-sizes (None: none found)."""

    center: np.ndarray
    normal: np.ndarray
    edges: np.ndarray
    half_sizes: np.ndarray
    handle: np.ndarray | None = None


def plane_inliers(points: np.ndarray, iterations: int, inlier_distance: float,
                  rng: np.random.Generator) -> np.ndarray:
    """Boolean mask of the (N, 3) ``points`` within ``inlier_distance`` (m) of the plane with the most inliers
    among ``iterations`` random triples (RANSAC); all of them when every triple is degenerate."""
    best, best_count = None, -1
    triples = rng.integers(0, len(points), size=(iterations, 3))
    for a, b, c in triples:
        n = np.cross(points[b] - points[a], points[c] - points[a])
        norm = np.linalg.norm(n)
        if norm < 1e-9:
            continue
        inliers = np.abs((points - points[a]) @ (n / norm)) < inlier_distance
        count = int(inliers.sum())
        if count > best_count:
            best, best_count = inliers, count
    return best if best is not None else np.ones(len(points), dtype=bool)


def part_frame(points: np.ndarray, cfg: RefineConfig, rng: np.random.Generator,
               colors: np.ndarray | None = None) -> PartFrame | None:
    """The dominant plane's frame of (N, 3) part points (with their (N, 3) RGB ``colors`` in [0, 1], if
    given, for the handle), or None with fewer than ``cfg.min_points``."""
    valid = np.isfinite(points).all(1) & (points[:, 2] > 0) & (points[:, 2] < cfg.max_depth)
    points, colors = points[valid], None if colors is None else colors[valid]
    if len(points) < cfg.min_points:
        return None
    on_plane = plane_inliers(points, cfg.iterations, cfg.inlier_distance, rng)
    plane = points[on_plane]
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
    edges, half = np.stack([e1, e2]), np.array([w / 2, h / 2])
    frame = PartFrame(center, normal, edges, half)
    return dataclasses.replace(frame, handle=_handle(points, colors, on_plane, frame, cfg))


def _handle(points: np.ndarray, colors: np.ndarray | None, on_plane: np.ndarray, frame: PartFrame,
            cfg: RefineConfig) -> np.ndarray | None:
    """Centroid, in half-sizes along ``frame.edges``, of the handle points inside the rectangle: those
    ``cfg.handle_offset`` in front of the plane, and those whose colour stands out from the panel's."""
    toward = frame.normal if frame.normal @ frame.center < 0 else -frame.normal  # the camera is at the origin
    rel = points - frame.center
    ab = rel @ frame.edges.T / np.maximum(frame.half_sizes, 1e-6)
    inside = (np.abs(ab) < cfg.handle_inside).all(1)
    lo, hi = cfg.handle_offset
    keep = inside & (rel @ toward > lo) & (rel @ toward < hi)
    panel = inside & on_plane
    if colors is not None and cfg.handle_color > 0 and panel.any():
        keep |= inside & (np.abs(colors - np.median(colors[panel], axis=0)).max(1) > cfg.handle_color)
    return ab[keep].mean(0) if keep.sum() >= cfg.handle_min_points else None


def refine_joint(motion_type: int, axis: np.ndarray, origin: np.ndarray, frame: PartFrame,
                 cfg: RefineConfig = RefineConfig()) -> tuple[np.ndarray, np.ndarray]:
    """(axis, origin) snapped to ``frame`` as the module docstring says; a fixed part is left as it is."""
    if motion_type not in (PRISMATIC, REVOLUTE):
        return axis, origin
    candidates = [frame.edges[0], frame.edges[1]] + ([frame.normal] if motion_type == PRISMATIC else [])
    cos = np.array([float(c @ axis) for c in candidates])
    best, side = int(np.argmax(np.abs(cos))), None
    handle = frame.handle if cfg.handle_hinge and motion_type == REVOLUTE else None
    if handle is not None and np.abs(handle).max() >= cfg.handle_off_centre:
        off = int(np.argmax(np.abs(handle)))  # the handle is off-centre along this edge...
        best, side = 1 - off, -np.sign(handle[off])  # ...so the hinge runs along the other, on the far side
    new_axis = candidates[best] * (1.0 if cos[best] >= 0 else -1.0)
    if motion_type != REVOLUTE:
        return new_axis, origin
    other = 1 - best  # the in-plane edge perpendicular to the axis
    lines = [frame.center + s * frame.half_sizes[other] * frame.edges[other] for s in (1.0, -1.0)]
    dist = [np.linalg.norm((origin - p) - ((origin - p) @ new_axis) * new_axis) for p in lines]
    p = lines[int(np.argmin(dist)) if side is None else int(side < 0)]
    return new_axis, p + ((origin - p) @ new_axis) * new_axis


def refine_detections(det: dict, depth: np.ndarray, intrinsics: np.ndarray, cfg: RefineConfig = RefineConfig(),
                      rgb: np.ndarray | None = None) -> dict:
    """One image's plain detections (``predict.detections_to_numpy``) with refined ``axis`` / ``origin``;
    the head's outputs are kept as ``axis_head`` / ``origin_head``. ``rgb`` (H, W, 3) in [0, 1], if given,
    adds the colour cue of the handle."""
    out = dict(det)
    out["axis_head"], out["origin_head"] = det["axis"], det["origin"]
    if not cfg.enabled or len(det["masks"]) == 0:
        return out
    axes, origins = det["axis"].copy(), det["origin"].copy()
    for i, mask in enumerate(det["masks"]):
        rows, cols = np.nonzero(mask)
        points = back_project(depth, rows, cols, np.asarray(intrinsics))
        colors = None if rgb is None else rgb[rows, cols]
        frame = part_frame(points, cfg, np.random.default_rng([cfg.seed, i]), colors)
        if frame is not None:
            axes[i], origins[i] = refine_joint(int(det["motion_type"][i]), axes[i], origins[i], frame, cfg)
    out["axis"], out["origin"] = axes, origins
    return out
