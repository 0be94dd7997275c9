"""Geometric joint proposals of a segment: slide along its face normal, or swing about one of its 4 edges.

The detector's axes are often far off; a movable part's front face pins the plausible joints down to a
handful, so proposals from the face cover the true joint whenever the segment is right. Every axis is
oriented so that positive motion moves the part toward the viewer (opens it). World frame, metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.belief.particles import PRISMATIC, REVOLUTE

Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class FaceFrame:
    """A segment's front face: unit ``normal`` (3,) toward the viewer, in-plane unit edge directions
    ``u``, ``v`` (3,), the face's ``center`` (3,) on its plane, and its extents ``[u_lo, u_hi]``,
    ``[v_lo, v_hi]`` (metres, along ``u``/``v`` from ``center``)."""

    normal: np.ndarray
    u: np.ndarray
    v: np.ndarray
    center: np.ndarray
    u_range: tuple[float, float]
    v_range: tuple[float, float]


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def _dominant_direction(normals: np.ndarray, start: np.ndarray, cone_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean of the unit ``normals`` (P, 3) within ``cone_deg`` of a direction, iterated from ``start`` (3,):
    the direction (3,) and the (P,) bool inliers."""
    direction, cos = _unit(start), np.cos(np.deg2rad(cone_deg))
    inliers = normals @ direction >= cos
    for _ in range(5):
        if not inliers.any():
            break
        direction = _unit(normals[inliers].mean(axis=0))
        inliers = normals @ direction >= cos
    return direction, inliers


def _mode_azimuth(normals: np.ndarray) -> np.ndarray:
    """(3,) horizontal unit direction at the fullest 10-degree azimuth bin of ``normals`` (P, 3)."""
    azimuth = np.arctan2(normals[:, 1], normals[:, 0])
    bins = np.floor((azimuth + np.pi) / np.deg2rad(10)).astype(int) % 36
    a = (np.bincount(bins, minlength=36).argmax() + 0.5) * np.deg2rad(10) - np.pi
    return np.array([np.cos(a), np.sin(a), 0.0])


def face_frame(points: np.ndarray, normals: np.ndarray, viewer: np.ndarray, gravity_aligned: bool = True,
               edge_percentile: float = 1.0, cone_deg: float = 25.0) -> FaceFrame:
    """The front face of a segment: ``points`` (P >= 3, 3) world with unit ``normals`` (P, 3) (any sign),
    seen from ``viewer`` (3,) world.

    The face is the dominant normal direction among the points (normals turned toward the viewer): a
    part's front is its largest flat surface, and voting by normals keeps the cabinet top or side a sloppy
    mask spills onto from tilting it. With ``gravity_aligned``, the face is vertical (horizontal normal,
    vertical and horizontal edges) when more points have near-horizontal than near-vertical normals, else
    horizontal (a lid: normal +z, edges along its xy principal axes). Its edges lie at ``edge_percentile`` /
    ``100 - edge_percentile`` of the face's inliers (normals within ``cone_deg``) along ``u`` and ``v``; the
    plane at their median along the normal. Without enough inliers the face is the points' PCA plane.
    """
    points, normals = np.asarray(points, np.float64), np.asarray(normals, np.float64)
    centroid = points.mean(axis=0)
    normals = normals * np.where(((viewer - points) * normals).sum(axis=1) >= 0, 1.0, -1.0)[:, None]
    _, vecs = np.linalg.eigh(np.cov((points - centroid).T))
    pca_normal = vecs[:, 0] if vecs[:, 0] @ (viewer - centroid) >= 0 else -vecs[:, 0]
    if gravity_aligned:
        horizontal = np.abs(normals[:, 2]) < np.sin(np.deg2rad(cone_deg))
        vertical = np.abs(normals[:, 2]) > np.cos(np.deg2rad(cone_deg))
        if horizontal.sum() >= vertical.sum() and horizontal.any():
            flat = normals[horizontal] * [1.0, 1.0, 0.0]
            normal, _ = _dominant_direction(flat / np.linalg.norm(flat, axis=1, keepdims=True),
                                            _mode_azimuth(flat), cone_deg)
            v = Z.copy()
        else:
            normal = Z if viewer[2] >= centroid[2] else -Z
            _, vecs2 = np.linalg.eigh(np.cov((points[:, :2] - centroid[:2]).T))
            v = np.r_[vecs2[:, 1], 0.0]
        inliers = normals @ normal >= np.cos(np.deg2rad(cone_deg))
    else:
        normal, inliers = _dominant_direction(normals, pca_normal, cone_deg)
        v = _unit(vecs[:, 2] - (vecs[:, 2] @ normal) * normal)
    if inliers.sum() < 3:
        inliers = np.ones(len(points), bool)
        if not gravity_aligned:
            normal = pca_normal
            v = _unit(vecs[:, 2] - (vecs[:, 2] @ normal) * normal)
    u = np.cross(v, normal)
    rel = points[inliers] - centroid
    pu, pv, pn = rel @ u, rel @ v, rel @ normal
    lo, hi = edge_percentile, 100.0 - edge_percentile
    u_lo, u_hi = np.percentile(pu, [lo, hi])
    v_lo, v_hi = np.percentile(pv, [lo, hi])
    center = centroid + np.median(pn) * normal + 0.5 * (u_lo + u_hi) * u + 0.5 * (v_lo + v_hi) * v
    du, dv = 0.5 * (u_hi - u_lo), 0.5 * (v_hi - v_lo)
    return FaceFrame(normal, u, v, center, (-du, du), (-dv, dv))


def orient_toward_viewer(joint_type: int, axis: np.ndarray, origin: np.ndarray, part_center: np.ndarray,
                         viewer: np.ndarray) -> np.ndarray:
    """``axis`` (3,) or its negation, whichever makes a small positive motion move ``part_center`` toward
    ``viewer``: prismatic along it, revolute right-handed about the line through ``origin``."""
    to_viewer = viewer - part_center
    if joint_type == PRISMATIC:
        return axis if axis @ to_viewer >= 0 else -axis
    if joint_type == REVOLUTE:
        velocity = np.cross(axis, part_center - origin)
        return axis if velocity @ to_viewer >= 0 else -axis
    return axis


def geometric_proposals(points: np.ndarray, normals: np.ndarray, viewer: np.ndarray, gravity_aligned: bool = True,
                        edge_percentile: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Five joints of a segment (``points`` (P, 3) world, ``normals`` (P, 3)) seen from ``viewer`` (3,):
    prismatic along the face normal (origin: the points' centroid), then revolute about the face's u-low,
    u-high, v-low and v-high edges (origin: the edge's midpoint).

    Returns types (5,) int64, axes (5, 3), origins (5, 3) and, per proposal, the unit in-face direction
    (5, 3) across its edge (zero for the prismatic one), along which a sampler may jitter the edge.
    """
    face = face_frame(points, normals, viewer, gravity_aligned, edge_percentile)
    c, u, v = face.center, face.u, face.v
    types = np.array([PRISMATIC] + [REVOLUTE] * 4, np.int64)
    origins = np.stack([np.asarray(points, np.float64).mean(axis=0),
                        c + face.u_range[0] * u, c + face.u_range[1] * u,
                        c + face.v_range[0] * v, c + face.v_range[1] * v])
    axes = np.stack([face.normal, v, v, u, u])
    axes = np.stack([orient_toward_viewer(t, a, o, c, viewer) for t, a, o in zip(types, axes, origins)])
    across = np.stack([np.zeros(3), u, u, v, v])
    return types, axes, origins, across
