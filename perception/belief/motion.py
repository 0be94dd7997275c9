"""A joint fitted to a part's observed motion: its front plane before and after a pull.

The closed views' hypotheses put a hinge at an edge of the candidate's segment; where the segment holds
body points (a detector mask leaking onto the frame) no hypothesis is near the true hinge, and no update
can recover it. A pull shows the motion itself: the observed points that changed near the segment lie on
the part's front at its new pose. A door's front planes before and after meet at its hinge line (to
within its thickness times the tangent of half the angle), a drawer's are parallel and offset along the
pull. World frame, metres and radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from perception.detector.refine import plane_inliers

PRISMATIC, REVOLUTE = 0, 1  # indices into perception.belief.particles.JOINT_TYPES


@dataclass(frozen=True)
class MotionFitConfig:
    """When and how a pull's cloud gives a joint hypothesis (``fit_motion``)."""

    particles: int = 5
    """How many of the least likely particles an update replaces by the fitted joint (0: off): a quarter of
    the plan stage's 20, the one value tried (on the real training objects: docs/results.md, issue 21's
    fourth step)."""
    change_radius: float = 0.015
    """An observed point farther than this (m) from every before point has moved (the observation model's
    ``change_radius``: above the 1 cm voxels' sampling gaps)."""
    reach: float = 0.3
    """Changed points farther than this (m) from the segment belong to something else."""
    min_points: int = 50
    """Fewest changed points near the segment, and plane inliers on each side, for a fit."""
    inlier_distance: float = 0.005
    """RANSAC plane tolerance, metres (``perception.detector.refine.plane_inliers``)."""
    iterations: int = 200
    """RANSAC triples per plane."""
    revolute_min_deg: float = 1.5
    """Planes turned by at least this much give a revolute candidate."""
    prismatic_max_deg: float = 6.0
    """Planes within this of parallel, offset by ``min_offset`` or more, give a prismatic candidate; where
    both candidates exist, the one whose motion puts the face's points nearer the observed ones is the fit
    (a drawer's before plane, fitted on a segment holding some body, can be a few degrees off)."""
    min_offset: float = 0.015
    """Least travel along the normal (m) that reads as a prismatic motion."""
    snap_deg: float = 15.0
    """A hinge within this of vertical or of the face's horizontal is snapped to it (cabinet hinges are), a
    slide within this of horizontal to horizontal."""
    hinge_reach: float = 0.1
    """A hinge line farther than this (m) from every segment point is no hinge of the segment."""
    jitter: float = 0.01
    """Standard deviation (m) of the fitted origin's shift across the replaced particles (its uncertainty)."""

    def __post_init__(self) -> None:
        if self.particles < 0:
            raise ValueError(f"MotionFitConfig.particles={self.particles} must be >= 0")
        if self.min_points < 3:
            raise ValueError(f"MotionFitConfig.min_points={self.min_points} must be >= 3 (a plane)")
        for name in ("change_radius", "reach", "inlier_distance", "min_offset", "hinge_reach"):
            if not getattr(self, name) > 0:
                raise ValueError(f"MotionFitConfig.{name}={getattr(self, name)} must be > 0 (metres)")
        if not 0 < self.revolute_min_deg <= self.prismatic_max_deg:
            raise ValueError(f"MotionFitConfig: revolute_min_deg={self.revolute_min_deg} must be in "
                             f"(0, prismatic_max_deg={self.prismatic_max_deg}]")


@dataclass(frozen=True)
class FittedMotion:
    """``joint_type`` (PRISMATIC / REVOLUTE), unit ``axis`` (3,) oriented so that a positive motion moves the
    part toward the viewer, ``origin`` (3,) on it, and ``amount`` (m or rad) moved from the before pose."""

    joint_type: int
    axis: np.ndarray
    origin: np.ndarray
    amount: float


def _plane(points: np.ndarray, config: MotionFitConfig, rng: np.random.Generator,
           viewer: np.ndarray) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """(unit normal toward ``viewer``, centroid of the inliers, inlier count, the inliers) of the dominant
    plane of ``points``."""
    best = plane_inliers(points, config.iterations, config.inlier_distance, rng)
    on = points[best]
    centre = on.mean(axis=0)
    normal = np.linalg.svd(on - centre, full_matrices=False)[2][2]
    return (normal if (viewer - centre) @ normal >= 0 else -normal), centre, len(on), on


def _snap(axis: np.ndarray, normal: np.ndarray, max_deg: float) -> np.ndarray:
    """``axis`` replaced by world vertical or by the face's horizontal (normal x vertical) where within
    ``max_deg`` of it (sign kept)."""
    up = np.array([0.0, 0.0, 1.0])
    across = np.cross(normal, up)
    for d in (up, across):
        norm = np.linalg.norm(d)
        if norm < 1e-9:
            continue
        d = d / norm
        if np.degrees(np.arccos(min(1.0, abs(float(axis @ d))))) <= max_deg:
            return d if axis @ d >= 0 else -d
    return axis


def fit_motion(segment: np.ndarray, before: np.ndarray, after: np.ndarray, viewer: np.ndarray,
               config: MotionFitConfig, rng: np.random.Generator) -> FittedMotion | None:
    """The joint that moved ``segment`` (n, 3: the part's points before, a subset of ``before``) to where
    ``after`` (m, 3: the observed cloud) shows it, or None when the cloud shows no clear plane motion.

    before: (N, 3) the whole before cloud; viewer: (3,) camera centre (orients axes and normals)."""
    segment, before, after = (np.asarray(x, np.float64).reshape(-1, 3) for x in (segment, before, after))
    if len(segment) < config.min_points or len(after) == 0:
        return None
    changed = after[cKDTree(before).query(after)[0] > config.change_radius]
    if len(changed) < config.min_points:
        return None
    near = changed[cKDTree(segment).query(changed)[0] <= config.reach]
    if len(near) < config.min_points:
        return None
    n0, m0, c0, face = _plane(segment, config, rng, viewer)
    n1, m1, c1, _ = _plane(near, config, rng, viewer)
    if min(c0, c1) < config.min_points:
        return None
    angle = float(np.arccos(np.clip(abs(n0 @ n1), 0.0, 1.0)))
    candidates = []
    if np.degrees(angle) >= config.revolute_min_deg:
        candidates.append(_hinge(segment, n0, m0, n1, m1, angle, viewer, config))
    offset = float(n1 @ (m1 - m0))
    if np.degrees(angle) <= config.prismatic_max_deg and offset >= config.min_offset:
        candidates.append(FittedMotion(PRISMATIC, _level(n1, config.snap_deg), m0, offset))
    candidates = [c for c in candidates if c is not None]
    if len(candidates) < 2:
        return candidates[0] if candidates else None
    tree = cKDTree(near)
    return min(candidates, key=lambda c: float(np.median(tree.query(displaced(c, face))[0])))


def _hinge(segment: np.ndarray, n0: np.ndarray, m0: np.ndarray, n1: np.ndarray, m1: np.ndarray, angle: float,
           viewer: np.ndarray, config: MotionFitConfig) -> FittedMotion | None:
    """The revolute candidate: the line where the before and after planes meet (None when no segment point
    lies within ``hinge_reach`` of it)."""
    line = np.cross(n0, n1)
    line /= np.linalg.norm(line)
    # the point of both planes nearest the before face's centre
    point = np.linalg.solve(np.stack([n0, n1, line]), np.array([n0 @ m0, n1 @ m1, line @ m0]))
    axis = _snap(line, n0, config.snap_deg)
    rel = segment - point
    if np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1).min() > config.hinge_reach:
        return None
    if np.cross(axis, m0 - point) @ (viewer - m0) < 0:  # open toward the viewer
        axis = -axis
    return FittedMotion(REVOLUTE, axis, point, angle)


def _level(direction: np.ndarray, max_deg: float) -> np.ndarray:
    """``direction`` made horizontal where within ``max_deg`` of horizontal (drawers slide level)."""
    flat = np.array([direction[0], direction[1], 0.0])
    norm = np.linalg.norm(flat)
    if norm > 1e-9 and np.degrees(np.arccos(min(1.0, norm))) <= max_deg:
        return flat / norm
    return direction


def displaced(fit: FittedMotion, points: np.ndarray) -> np.ndarray:
    """(n, 3) ``points`` moved by ``fit``: along its axis, or about its hinge line (right-handed)."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    if fit.joint_type == PRISMATIC:
        return points + fit.amount * fit.axis
    k, rel = fit.axis, points - fit.origin
    c, s = np.cos(fit.amount), np.sin(fit.amount)
    return fit.origin + rel * c + np.cross(k, rel) * s + np.outer(rel @ k, k) * (1.0 - c)


def membership(fit: FittedMotion, points: np.ndarray, observed: np.ndarray,
               config: MotionFitConfig) -> tuple[np.ndarray, np.ndarray]:
    """((n,) bool moved, (n,) bool static): which before ``points`` the ``observed`` cloud shows where ``fit``
    puts them and nothing where they were, and which the reverse. Points the fit moves less than twice the
    change radius (near a hinge) and points the camera shows in neither place are neither."""
    tree = cKDTree(np.asarray(observed, np.float64).reshape(-1, 3))
    points = np.asarray(points, np.float64).reshape(-1, 3)
    moved_to = displaced(fit, points)
    d_moved, d_static = tree.query(moved_to)[0], tree.query(points)[0]
    clear = np.linalg.norm(moved_to - points, axis=1) > 2 * config.change_radius
    r = config.change_radius
    return clear & (d_moved <= r) & (d_static > r), clear & (d_static <= r) & (d_moved > r)


def refined_segment(fit: FittedMotion, points: np.ndarray, segments: np.ndarray, link: int,
                    observed: np.ndarray, config: MotionFitConfig) -> np.ndarray:
    """(N,) bool: candidate ``link``'s segment (a row of ``segments``, (K, N) over ``points``) without the
    points the pull shows static, with the points near it that the pull shows moving with it, the body's
    or another candidate's (a part the detector split in two: both segments then hold them)."""
    seg = segments[link]
    near = cKDTree(points[seg]).query(points)[0] <= config.reach
    moved, static = membership(fit, points, observed, config)
    return (seg & ~static) | (moved & near)
