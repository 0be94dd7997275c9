"""A floating, force-limited gripper that drags a link point through waypoints (Where2Act-style).

"Closing" on a link attaches the gripper to it at a world point as a Cartesian spring anchored in the link
frame (docs/platform.md: such a spring pulls drawers and doors along their true joint). The spring's target
moves through the waypoints at a constant speed; the force is clipped to ``max_force``, so a hand weaker
than the base's sliding friction can never drag the object, and a stronger one drags it when the
waypoints leave the link's true motion. With ``rotational_stiffness`` > 0 the grasp is rigid: a rotational
spring (torque clipped to ``max_torque``) also holds the link's orientation at the waypoints' rotations,
as an arm holding a handle does; with 0 (the default) the link turns freely about the grasp point.
Units: metres, seconds, newtons, radians.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # a type hint only: the planning domains import DragConfig without loading SAPIEN
    from perception.world.scene import CabinetWorld


@dataclass(frozen=True)
class DragConfig:
    """The spring gripper's gains, force limit and timing."""

    stiffness: float = 2000.0
    """Spring stiffness, N/m."""
    damping: float = 40.0
    """Spring damping, N s/m."""
    max_force: float = 40.0
    """Force limit of the hand, N."""
    speed: float = 0.15
    """Speed of the spring's target along the waypoints, m/s."""
    settle: float = 0.25
    """Seconds the final target is held."""
    stop_at_limit: bool = False
    """A guarded move: stop advancing the target once the link's joint reaches a limit it moved towards."""
    rotational_stiffness: float = 0.0
    """Stiffness of the grasp's rotational spring, N m/rad; 0: a point grasp (no torque). About the grasped
    link's own hinge the gains are capped for the link's inertia (``HINGE_STIFFNESS_STEP``)."""
    rotational_damping: float = 0.0
    """Damping of the rotational spring, N m s/rad."""
    max_torque: float = 0.0
    """Torque limit of the rotational spring, N m."""


def _rotvec(rot: np.ndarray) -> np.ndarray:
    """(3,) axis * angle (radians, in [0, pi]) of the rotation matrix ``rot`` (3, 3). Plain floats: it runs
    once per physics step, where numpy's per-call overhead would double the cost of a rigid-grasp drag."""
    (a, b, c), (d, e, f), (g, h, i) = rot.tolist()
    angle = math.acos(max(-1.0, min(1.0, (a + e + i - 1.0) / 2.0)))
    x, y, z = h - f, c - g, d - b
    if angle < 1e-6:
        return np.array([x / 2.0, y / 2.0, z / 2.0])
    if math.pi - angle < 1e-4:  # near a half turn the skew part vanishes: the axis is rot + I's largest column
        col = rot + np.eye(3)
        axis = col[:, int(np.argmax(np.linalg.norm(col, axis=0)))]
        return angle * axis / np.linalg.norm(axis)
    scale = angle / (2.0 * math.sin(angle))
    return np.array([scale * x, scale * y, scale * z])


HINGE_STIFFNESS_STEP = 0.05
"""Largest k dt^2 / I of the rotational spring about a grasped door's own hinge (explicit springs diverge
near 4; generated doors have I = 1e-3 - 0.5 kg m^2 about their hinge, so 300 N m/rad chatters at 1/240 s)."""
HINGE_DAMPING_STEP = 0.05
"""Largest c dt / I of the rotational damping about that hinge (explicit damping diverges at 2)."""


def _hinge_gains(link, config: DragConfig, dt: float) -> tuple[float, float]:
    """(stiffness, damping) of the rotational spring about ``link``'s own revolute joint axis: the
    configured gains, capped to what an explicit step of ``dt`` s integrates for the link's inertia about
    that axis (the rest of the object, which the other rotations move, is far heavier)."""
    pose = link.entity_pose * link.cmass_local_pose
    rot = pose.to_transformation_matrix()[:3, :3]
    joint = link.joint.get_global_pose().to_transformation_matrix()
    axis, lever = joint[:3, 0], pose.p - joint[:3, 3]
    lever = lever - (lever @ axis) * axis
    inertia = float(axis @ rot @ np.diag(link.inertia) @ rot.T @ axis + link.mass * lever @ lever)
    return (min(config.rotational_stiffness, HINGE_STIFFNESS_STEP * inertia / dt ** 2),
            min(config.rotational_damping, HINGE_DAMPING_STEP * inertia / dt))


def _exp(rotvecs: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations of ``rotvecs`` (..., 3) axis * angle (Rodrigues)."""
    rotvecs = np.asarray(rotvecs, np.float64)
    angle = np.linalg.norm(rotvecs, axis=-1)[..., None, None]
    unit = rotvecs / np.maximum(angle[..., 0], 1e-12)
    x, y, z = unit[..., 0], unit[..., 1], unit[..., 2]
    zero = np.zeros_like(x)
    k = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def drag_link(world: CabinetWorld, link_name: str, point: np.ndarray, waypoints: np.ndarray,
              config: DragConfig = DragConfig(), joint_index: int | None = None,
              rotations: np.ndarray | None = None) -> np.ndarray:
    """Drag ``link_name`` at world ``point`` (3,) through ``waypoints`` (T, 3); returns the anchor's final
    world position (3,). ``joint_index`` (into ``world.joint_names``) enables ``stop_at_limit``.
    ``rotations`` (T, 3, 3): world-frame rotation of the link at each waypoint relative to its orientation at
    grasp time (the identity where omitted), used when ``config.rotational_stiffness`` > 0."""
    link = world.links[link_name]
    grasp = link.entity_pose.to_transformation_matrix()
    local = np.linalg.inv(grasp) @ np.r_[point, 1.0]
    path = np.concatenate([np.asarray(point, float)[None], np.asarray(waypoints, float).reshape(-1, 3)])
    dt = world.config.timestep
    rigid = config.rotational_stiffness > 0
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    total = float(lengths.sum())
    move_steps = max(1, int(np.ceil(total / config.speed / dt)))
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    if rigid:  # the link's orientation at the grasp and each waypoint, interpolated per move step as the position
        relative = np.broadcast_to(np.eye(3), (len(path) - 1, 3, 3)) if rotations is None else \
            np.asarray(rotations, float).reshape(len(path) - 1, 3, 3)
        orient = np.concatenate([grasp[None, :3, :3], relative @ grasp[:3, :3]])
        turns = np.array([_rotvec(b @ a.T) for a, b in zip(orient[:-1], orient[1:])])
        arcs = total * np.arange(1, move_steps + 1) / move_steps
        segs = np.minimum(np.searchsorted(arc, arcs, side="right") - 1, len(lengths) - 1)
        fracs = np.minimum((arcs - arc[segs]) / np.maximum(lengths[segs], 1e-12), 1.0)
        step_rots = _exp(fracs[:, None] * turns[segs]) @ orient[segs]
        target_rot = orient[0]
        hinge = _hinge_gains(link, config, dt) if link.joint.type.startswith("revolute") else None
    q0 = world.get_joint_positions()[joint_index] if joint_index is not None else None
    lower, upper = (world.lower[joint_index], world.upper[joint_index]) if joint_index is not None else (0, 0)
    target, stopped = path[0], False
    for step in range(move_steps + int(config.settle / dt)):
        if step < move_steps and not stopped:
            s = total * (step + 1) / move_steps
            seg = min(int(np.searchsorted(arc, s, side="right")) - 1, len(lengths) - 1)
            frac = (s - arc[seg]) / max(lengths[seg], 1e-12)
            target = path[seg] + min(frac, 1.0) * (path[seg + 1] - path[seg])
            if rigid:
                target_rot = step_rots[step]
            if config.stop_at_limit and joint_index is not None:
                q = world.get_joint_positions()[joint_index]
                stopped = abs(q - q0) > 1e-3 and (q >= upper - 1e-3 or q <= lower + 1e-3)
        pose = link.entity_pose.to_transformation_matrix()
        anchor = (pose @ local)[:3]
        omega = link.get_angular_velocity()
        velocity = link.get_linear_velocity() + np.cross(omega, anchor - pose[:3, 3])
        force = config.stiffness * (target - anchor) - config.damping * velocity
        norm = np.linalg.norm(force)
        if norm > config.max_force:
            force *= config.max_force / norm
        link.add_force_at_point(force, anchor)
        if rigid:
            error = _rotvec(target_rot @ pose[:3, :3].T)
            torque = config.rotational_stiffness * error - config.rotational_damping * omega
            if hinge is not None:  # about its own hinge the link alone turns: gains it can integrate
                axis = link.joint.get_global_pose().to_transformation_matrix()[:3, 0]
                torque += ((hinge[0] - config.rotational_stiffness) * (error @ axis)
                           - (hinge[1] - config.rotational_damping) * (omega @ axis)) * axis
            norm = np.linalg.norm(torque)
            if norm > config.max_torque:
                torque *= config.max_torque / norm
            link.add_force_torque(np.zeros(3), torque)
        world.scene.step()
    return (link.entity_pose.to_transformation_matrix() @ local)[:3]
