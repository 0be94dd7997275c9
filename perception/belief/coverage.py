"""Coverage of a belief: is an object's true joint among its particles?

A hypothesis matches a true joint when the types agree (URDF ``continuous`` counts as revolute), the axes
are within ``angle_deg`` of each other (sign-insensitive: the belief orients axes to open toward the viewer,
the URDF may not), and, for revolute joints, the true origin lies within ``origin_distance`` of the
hypothesised axis line. Prismatic origins are not compared (any point on a slide gives the same motion).
A true link is *covered* when some particle's joint of a candidate link whose segment matches the link's
observed points (IoU >= ``segment_iou``) matches its joint. World frame, metres, degrees.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.belief.particles import JOINT_TYPES, KinematicBelief


@dataclass(frozen=True)
class CoverageConfig:
    """Tolerances of a match."""

    angle_deg: float = 10.0
    """Largest angle between hypothesised and true axis, degrees (sign-insensitive)."""
    origin_distance: float = 0.02
    """Largest distance of the true revolute origin from the hypothesised axis line, metres."""
    segment_iou: float = 0.3
    """Smallest IoU of a candidate link's segment with the true link's observed points for it to stand for
    that link."""


@dataclass(frozen=True)
class TrueJoint:
    """A movable link's joint at the observed (rest) pose, world frame: ``type`` prismatic / revolute,
    unit ``axis`` (3,), ``origin`` (3,) a point on it, ``entity`` the link's SAPIEN segmentation id."""

    link: str
    joint: str
    type: str
    axis: np.ndarray
    origin: np.ndarray
    entity: int


def axis_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sign-insensitive angle between directions ``a`` (..., 3) and ``b`` (3,) or (..., 3), degrees."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    cos = np.abs((a * b).sum(-1)) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.rad2deg(np.arccos(np.clip(cos, 0.0, 1.0)))


def point_line_distance(point: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Distance (metres) of ``point`` (3,) from the lines through ``origin`` (..., 3) along ``axis`` (..., 3)."""
    axis = np.asarray(axis, np.float64)
    unit = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    rel = np.asarray(point, np.float64) - np.asarray(origin, np.float64)
    return np.linalg.norm(np.cross(rel, unit), axis=-1)


def joint_matches(joint_type: np.ndarray, axis: np.ndarray, origin: np.ndarray, truth: TrueJoint,
                  config: CoverageConfig = CoverageConfig()) -> np.ndarray:
    """(...) bool: which hypotheses (type indices into ``JOINT_TYPES`` (...), axes (..., 3), origins
    (..., 3)) match ``truth``."""
    want = JOINT_TYPES.index("revolute" if truth.type in ("revolute", "continuous") else truth.type)
    ok = (np.asarray(joint_type) == want) & (axis_angle_deg(axis, truth.axis) <= config.angle_deg)
    if JOINT_TYPES[want] == "revolute":
        ok &= point_line_distance(truth.origin, origin, axis) <= config.origin_distance
    return ok


def segment_iou(segments: np.ndarray, truth_mask: np.ndarray) -> np.ndarray:
    """(K,) IoU of each (K, N) bool segment with the (N,) bool true link mask."""
    inter = (segments & truth_mask[None]).sum(axis=1)
    union = (segments | truth_mask[None]).sum(axis=1)
    return np.divide(inter, union, out=np.zeros(len(segments)), where=union > 0)


def link_coverage(belief: KinematicBelief, truth: TrueJoint, truth_mask: np.ndarray,
                  config: CoverageConfig = CoverageConfig()) -> dict:
    """How ``belief`` covers one true link whose observed points are ``truth_mask`` (N,) bool.

    Returns ``observed`` (the link has points), ``segment_found`` (some candidate has IoU >= segment_iou),
    ``best_iou``, ``covered`` (a matching particle on a matching candidate), ``covered_any_segment`` (a
    matching particle on any candidate), ``matching_fraction`` (share of particles that match on a matching
    candidate) and, where ``meta["joint_source"]`` exists, ``covered_by`` {source: bool}.
    """
    truth_mask = np.asarray(truth_mask, bool)
    ious = segment_iou(belief.segments, truth_mask)
    candidates = np.nonzero(ious >= config.segment_iou)[0]
    match = joint_matches(belief.joint_type, belief.axis, belief.origin, truth, config)  # (M, K)
    on_segment = match[:, candidates]
    out = {"link": truth.link, "joint": truth.joint, "type": truth.type, "observed": bool(truth_mask.any()),
           "segment_found": bool(len(candidates)), "best_iou": float(ious.max()) if len(ious) else 0.0,
           "covered": bool(on_segment.any()), "covered_any_segment": bool(match.any()),
           "matching_fraction": float(on_segment.any(axis=1).mean())}
    if "joint_source" in belief.meta:
        source = np.asarray(belief.meta["joint_source"])[:, candidates]
        names = belief.meta.get("joint_source_names", [])
        out["covered_by"] = {name: bool((on_segment & (source == i)).any()) for i, name in enumerate(names)}
    return out
