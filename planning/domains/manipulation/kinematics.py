"""Analytic motion of one hypothesised joint: where a link point goes, and what a compliant pull does.

A joint is (type, axis a, origin o, lower, upper) in the world frame; its value q is metres (prismatic) or
radians (revolute, right-handed about a). ``move(joint, dq, x)`` moves link points x (n, 3) by dq from
where they are. A compliant gripper dragging a link point towards a target moves the joint to the value
whose point is nearest the target (``follow``); what it cannot follow is the deviation that the gripper's
force then pushes into the object's base (``deviation``; with a rigid grasp the link's orientation is
commanded too, and the base is carried by the rotation the joint cannot follow).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

PRISMATIC, REVOLUTE, FIXED = 0, 1, 2


class Joint(NamedTuple):
    """One joint hypothesis: ``kind`` (PRISMATIC / REVOLUTE / FIXED), unit ``axis`` (3,), ``origin`` (3,)
    a point on the axis, limits ``lower``/``upper`` (metres or radians)."""

    kind: int
    axis: np.ndarray
    origin: np.ndarray
    lower: float
    upper: float


def rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations by ``angle`` (...,) radians about the unit ``axis`` (3,) (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    angle = np.asarray(angle, dtype=np.float64)[..., None, None]
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def move(joint: Joint, dq: float, points: np.ndarray) -> np.ndarray:
    """(n, 3) ``points`` (world, on the link) after the joint moves by ``dq`` (m or rad); FIXED: unchanged."""
    if joint.kind == PRISMATIC:
        return points + dq * joint.axis
    if joint.kind == REVOLUTE:
        rot = rotation(joint.axis, dq)
        return (points - joint.origin) @ rot.T + joint.origin
    return points


def move_along(joint: Joint, dq: np.ndarray, point: np.ndarray) -> np.ndarray:
    """(T, 3) positions of one link ``point`` (3,) after each motion ``dq`` (T,) of the joint."""
    dq = np.asarray(dq, dtype=np.float64)
    if joint.kind == PRISMATIC:
        return point + dq[:, None] * joint.axis
    if joint.kind == REVOLUTE:
        return np.einsum("tij,j->ti", rotation(joint.axis, dq), point - joint.origin) + joint.origin
    return np.broadcast_to(point, (len(dq), 3)).copy()


def rotations_along(joint: Joint, dq: np.ndarray) -> np.ndarray:
    """(T, 3, 3) world-frame rotations of the link after each motion ``dq`` (T,) of the joint (identity
    for PRISMATIC and FIXED)."""
    dq = np.asarray(dq, dtype=np.float64)
    if joint.kind == REVOLUTE:
        return rotation(joint.axis, dq)
    return np.broadcast_to(np.eye(3), (len(dq), 3, 3)).copy()


def follow(joint: Joint, q: float, point: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(T,) joint values a compliant pull reaches when link ``point`` (3,), now at joint value ``q``, is
    dragged towards each of ``targets`` (T, 3): the value within the limits whose point is nearest
    the target (exact for both joint types; FIXED stays at ``q``)."""
    targets = np.asarray(targets, dtype=np.float64).reshape(-1, 3)
    if joint.kind == PRISMATIC:
        dq = (targets - point) @ joint.axis
    elif joint.kind == REVOLUTE:
        a = joint.axis
        r0 = point - joint.origin
        r0 = r0 - (r0 @ a) * a
        r1 = targets - joint.origin
        r1 = r1 - (r1 @ a)[:, None] * a
        dq = np.arctan2(np.cross(r0, r1) @ a, r1 @ r0)
    else:
        return np.full(len(targets), float(q))
    return np.clip(q + dq, joint.lower, joint.upper)


def deviation(true: Joint, q: float, point: np.ndarray, targets: np.ndarray, guard: float = 1e-3,
              rotations: np.ndarray | None = None, centre: np.ndarray | None = None) -> tuple[float, float]:
    """Drag a link ``point`` (3,) of the ``true`` joint at value ``q`` through ``targets`` (T, 3) in order.

    Returns (largest deviation, metres; final joint value). The deviation at a target is the distance
    between it and where the point could follow. With ``rotations`` (T, 3, 3), the link's commanded
    world-frame rotation at each target (a rigid grasp), it is how far the base point ``centre`` (3,) moves
    when the hand carries the whole object rigidly from where the link could follow to the commanded pose.
    A guarded move: once the joint reaches its limit in the direction of motion (within ``guard``) the
    controller stops, so pulling past a drawer's stop does not count as deviation.
    """
    values = follow(true, q, point, targets)
    reached = move_along(true, values - q, point)
    if rotations is None:
        gaps = np.linalg.norm(np.asarray(targets) - reached, axis=1)
    else:
        residual = np.asarray(rotations) @ np.swapaxes(rotations_along(true, values - q), 1, 2)
        carried = np.einsum("tij,tj->ti", residual, centre - reached) + targets
        gaps = np.linalg.norm(carried - centre, axis=1)
    if true.kind != FIXED:
        at_limit = np.nonzero((values >= true.upper - guard) | (values <= true.lower + guard))[0]
        at_limit = at_limit[np.abs(values[at_limit] - q) > guard]  # a limit it moved onto, not started at
        if len(at_limit):
            stop = at_limit[0]  # the controller feels the stop here: this waypoint's overshoot is not pushed
            return float(gaps[:stop].max()) if stop else 0.0, float(values[stop])
    return float(gaps.max()) if len(gaps) else 0.0, float(values[-1]) if len(values) else float(q)
