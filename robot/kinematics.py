"""Analytic motion of one hypothesised joint: where a link point goes, and what a compliant pull does.

A joint is (type, axis a, origin o, lower, upper) in the world frame; its value q is metres (prismatic) or
radians (revolute, right-handed about a). ``move(joint, dq, x)`` moves link points x (n, 3) by dq from
where they are. A compliant gripper dragging a link point towards a target moves the joint to the value
whose point is nearest the target (``follow``); what it cannot follow is the deviation that the gripper's
force then pushes into the object's base (``deviation``; with a rigid grasp the link's orientation is
commanded too, and the base is carried by the rotation the joint cannot follow). A weak compliant hand
moves the joint only as far as its spring force beats the joint's holding drive and the link's weight
(``compliant_pull``, with ``holding_limit`` the world's drive): a pull close to a hinge turns nothing.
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


_EYE = np.eye(3)
_SKEWS: dict = {}
"""Memo of ``_skew`` by the axis' bytes (the planner rotates about a few dozen hypothesised axes ~10^5 times)."""


def rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations by ``angle`` (...,) radians about the unit ``axis`` (3,) (Rodrigues)."""
    k, kk = _skew(axis)
    angle = np.asarray(angle, dtype=np.float64)[..., None, None]
    return _EYE + np.sin(angle) * k + (1.0 - np.cos(angle)) * kk


def _skew(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, K @ K) of the unit ``axis`` (3,): K x = axis x x."""
    axis = np.asarray(axis, np.float64)
    key = axis.tobytes()
    got = _SKEWS.get(key)
    if got is None:
        x, y, z = axis
        k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        got = (k, k @ k)
        if len(_SKEWS) < 4096:
            _SKEWS[key] = got
    return got


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of (..., 3) arrays with the same arithmetic (a1 b2 - a2 b1, ...) without its overhead."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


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
        dq = np.arctan2(cross(r0, r1) @ a, r1 @ r0)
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


GRAVITY_VECTOR = np.array([0.0, 0.0, -9.81])
"""Gravitational acceleration, world frame (z up), m/s^2."""


def holding_limit(joint: Joint, mass: float, centre: np.ndarray, base_limit: float, gravity_factor: float) -> float:
    """Force (N, prismatic) / torque (N m, revolute) limit of the drive that holds ``joint`` still, as the world
    sets it (``perception.world.scene.CabinetWorld``): ``base_limit``, raised to ``gravity_factor`` x the
    largest gravity load of the child link (``mass`` kg, centre of mass ``centre`` (3,), world) over its range:
    a flap's hinge holds 1.5x its weight times the centre's distance from the hinge; 0 for FIXED."""
    if joint.kind == PRISMATIC:
        load = mass * abs(float(joint.axis @ GRAVITY_VECTOR))
    elif joint.kind == REVOLUTE:
        lever = float(np.linalg.norm(np.cross(joint.axis, centre - joint.origin)))
        load = mass * lever * float(np.linalg.norm(np.cross(joint.axis, GRAVITY_VECTOR)))
    else:
        return 0.0
    return max(base_limit, gravity_factor * load)


def compliant_pull(joint: Joint, q: float, point: np.ndarray, target: np.ndarray, stiffness: float,
                   max_force: float, hold: float, mass: float = 0.0, centre: np.ndarray | None = None,
                   friction: float = 0.0, samples: int = 48) -> float:
    """Joint value where a compliant pull comes to rest (quasi-static).

    The hand is a spring of ``stiffness`` N/m from link ``point`` (3,), at joint value ``q``, to ``target``
    (3,), its force clipped to ``max_force`` N. The joint is held by a drive that yields at ``hold`` (N or
    N m, ``holding_limit``) and the link's weight (``mass`` kg at its centre of mass ``centre`` (3,), at ``q``)
    acts on it. From ``q`` towards ``follow``'s value (the nearest point to the target, where the spring's
    pull along the motion vanishes) the joint advances while the spring's generalized force along the
    motion plus gravity's exceeds ``hold`` plus the joint's friction, ``friction`` x the force the joint
    bears (PhysX's joint friction coefficient: the hand's pull and the weight, less their part along a
    slide), and stops where it first does not (``samples`` values, linear in between). So a pull whose force
    times its lever about the hinge cannot beat the drive, the friction and the weight leaves the joint at
    ``q``: 15 N, 2.7 cm from a flap's hinge, against 0.5 N m, does not open it.
    """
    target = np.asarray(target, np.float64).reshape(3)
    end = float(follow(joint, q, point, target[None])[0])
    if joint.kind == FIXED or abs(end - q) < 1e-9:
        return float(q)
    values = np.linspace(q, end, samples)
    dq = values - q
    reached = move_along(joint, dq, point)
    force = stiffness * (target - reached)
    norm = np.linalg.norm(force, axis=1)
    force *= np.minimum(1.0, max_force / np.maximum(norm, 1e-12))[:, None]
    load = force + mass * GRAVITY_VECTOR  # what the joint bears (quasi-static)
    if joint.kind == PRISMATIC:
        drive = load @ joint.axis
        load = load - drive[:, None] * joint.axis
    else:
        drive = np.einsum("ti,ti->t", force, cross(joint.axis, reached - joint.origin))
        if mass > 0 and centre is not None:
            com = move_along(joint, dq, np.asarray(centre, np.float64))
            drive = drive + mass * cross(joint.axis, com - joint.origin) @ GRAVITY_VECTOR
    drive = np.sign(end - q) * drive - hold - friction * np.linalg.norm(load, axis=1)
    stuck = np.flatnonzero(drive <= 0.0)
    if not len(stuck):
        return end
    j = int(stuck[0])
    if j == 0:
        return float(q)
    t = drive[j - 1] / (drive[j - 1] - drive[j])
    return float(values[j - 1] + t * (values[j] - values[j - 1]))
