"""The object's base as the planner sees it from its views: a box over the belief's body points.

The body points are those on no candidate link (all points when fewer than 4 are); the box stands on the
table (its bottom is the lowest observed point: the oracle and the belief stage drop points below the
table top), faces the way the candidate links' normals point on average, and is at least
``MIN_BASE_DEPTH`` deep (one view may see only the front). The physics backend builds it as the base's
collision box; the kinematic backend measures the base's motion at its centre, as the judge measures the
true base at its root link's origin (the generated objects' bounding-box centre). World frame, metres.
"""
from __future__ import annotations

import numpy as np

from robot.model import ArticulatedModel

MIN_BASE_DEPTH = 0.3
"""Smallest depth of the base box behind its front, m (generated cabinets are 0.31-0.47 m deep)."""


def base_box(model: ArticulatedModel, min_depth: float = MIN_BASE_DEPTH) -> tuple[np.ndarray, np.ndarray, float]:
    """(pose (4, 4) of the box centre, x pointing into the object, z up; (3,) half extents; table top z)."""
    points = model.belief.points
    body = points[~model.belief.segments.any(axis=0)]
    if len(body) < 4:
        body = points
    front = np.sum([n * np.array([1.0, 1.0, 0.0]) for n in model.normals], axis=0)
    if np.linalg.norm(front) < 1e-6:
        front = np.array([-1.0, 0.0, 0.0])
    x = -front / np.linalg.norm(front)
    rot = np.stack([x, np.cross([0.0, 0.0, 1.0], x), [0.0, 0.0, 1.0]], axis=1)
    local = body @ rot
    lo, hi = local.min(axis=0), local.max(axis=0)
    top = float(points[:, 2].min())
    lo[2] = top
    hi[0] = max(hi[0], lo[0] + min_depth)
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, rot @ ((lo + hi) / 2)
    return pose, (hi - lo) / 2, top
