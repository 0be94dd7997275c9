"""Predicting what the camera will see after a controller outcome, for every particle.

A particle hypothesises, per movable link, the link's points in the before view (a segment of the
observed cloud), its joint type, axis, origin and limits. A controller outcome moves one link by some amount
along / about its hypothesised joint. The prediction moves that link's before-points by the joint
displacement, keeps every other point where it was, and keeps only the points the camera would still see
(``visibility``): moved behind a rail or the frame, they are dropped. Surfaces the motion newly exposes (a
drawer's inside) were never observed and cannot be predicted; the robust distances
(``ObservationModelConfig.distance``: ``changed``, ``percentile``) are what tolerate them.
All points are world frame, metres; angles radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.observation.scene import PredictedScene
from perception.observation.visibility import PinholeCamera, VisibilityConfig, visible_mask

JOINT_TYPES = ("prismatic", "revolute")


@dataclass(frozen=True)
class JointHypothesis:
    """One hypothesised joint, world frame: ``axis`` (3,) direction, ``origin`` (3,) a point on the axis,
    limits ``lower``/``upper`` (metres or radians) and the ``current`` value in the before view."""

    type: str
    axis: np.ndarray
    origin: np.ndarray
    lower: float = -np.inf
    upper: float = np.inf
    current: float = 0.0

    def __post_init__(self) -> None:
        if self.type not in JOINT_TYPES:
            raise ValueError(f"JointHypothesis.type={self.type!r}, expected one of {JOINT_TYPES}")
        axis = np.asarray(self.axis, dtype=np.float64).reshape(3)
        norm = np.linalg.norm(axis)
        if not norm > 1e-9:
            raise ValueError(f"JointHypothesis.axis={axis} has no direction")
        object.__setattr__(self, "axis", axis / norm)
        object.__setattr__(self, "origin", np.asarray(self.origin, dtype=np.float64).reshape(3))

    def clipped_motion(self, amount: float) -> float:
        """The part of ``amount`` the limits allow from ``current`` (metres or radians)."""
        return float(np.clip(self.current + amount, self.lower, self.upper) - self.current)

    def displacement(self, amount: float) -> np.ndarray:
        """(4, 4) world transform taking the link's points from the before view to ``amount`` further
        along (prismatic, metres) or about (revolute, radians, right-handed about ``axis``) the joint."""
        out = np.eye(4)
        if self.type == "prismatic":
            out[:3, 3] = amount * self.axis
            return out
        x, y, z = self.axis
        k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        rot = np.eye(3) + np.sin(amount) * k + (1.0 - np.cos(amount)) * (k @ k)
        out[:3, :3], out[:3, 3] = rot, self.origin - rot @ self.origin
        return out


@dataclass(frozen=True)
class LinkHypothesis:
    """A hypothesised movable link: which before-view points belong to it, and its joint."""

    mask: np.ndarray
    """(N,) bool over the before-view cloud."""
    joint: JointHypothesis


def predict_after_points(before: np.ndarray, link: LinkHypothesis, amount: float, camera: PinholeCamera,
                         visibility: VisibilityConfig = VisibilityConfig()) -> tuple[np.ndarray, np.ndarray]:
    """Predicted after-view cloud for moving ``link`` by ``amount`` (clipped to its limits).

    before: (N, 3) world before-view cloud. Returns the visible points (M, 3) world and their (M,) indices
    into ``before`` (so callers know which came from the moved link).
    """
    before = np.asarray(before, dtype=np.float64)
    mask = np.asarray(link.mask, bool)
    if mask.shape != (len(before),):
        raise ValueError(f"LinkHypothesis.mask has shape {mask.shape}, expected ({len(before)},)")
    moved = before.copy()
    t = link.joint.displacement(link.joint.clipped_motion(amount))
    moved[mask] = before[mask] @ t[:3, :3].T + t[:3, 3]
    keep = np.nonzero(visible_mask(moved, camera, visibility))[0]
    return moved[keep], keep


def predicted_scene(before: np.ndarray, links: list[LinkHypothesis], amounts: np.ndarray, camera: PinholeCamera,
                    visibility: VisibilityConfig = VisibilityConfig()) -> PredictedScene:
    """A ``PredictedScene`` of P particles, particle ``p`` moving ``links[p]`` by ``amounts[p]``.

    Each particle's prediction is two placements: its unmoved points (identity) and its moved link's
    before-points (the joint displacement), each restricted to what stays visible. Visibility masks that
    coincide (typically: the moved part hides nothing of the static body) share one segment, so the
    static body is queried once for all the particles that see it the same way.
    """
    before = np.asarray(before, dtype=np.float64)
    amounts = np.asarray(amounts, dtype=np.float64).reshape(-1)
    if len(links) != len(amounts):
        raise ValueError(f"predicted_scene: {len(links)} link hypotheses but {len(amounts)} amounts")
    segments: list[np.ndarray] = []
    keys: dict[bytes, int] = {}

    def segment_of(indices: np.ndarray) -> int:
        if len(indices) == 0:
            return -1
        key = np.packbits(np.isin(np.arange(len(before)), indices)).tobytes()
        if key not in keys:
            keys[key] = len(segments)
            segments.append(before[indices])
        return keys[key]

    index = np.full((len(links), 2), -1, np.int64)
    transforms = np.tile(np.eye(4), (len(links), 2, 1, 1))
    for p, (link, amount) in enumerate(zip(links, amounts)):
        _, keep = predict_after_points(before, link, amount, camera, visibility)
        moving = np.asarray(link.mask, bool)[keep]
        index[p, 0] = segment_of(keep[~moving])
        index[p, 1] = segment_of(keep[moving])
        transforms[p, 1] = link.joint.displacement(link.joint.clipped_motion(amount))
    return PredictedScene(tuple(segments), index, transforms)
