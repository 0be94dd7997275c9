"""A floating, force-limited gripper that drags a link point through waypoints (Where2Act-style).

"Closing" on a link attaches the gripper to it at a world point as a Cartesian spring anchored in the link
frame (PLATFORM.md: such a spring pulls drawers and doors along their true joint). The spring's target
moves through the waypoints at a constant speed; the force is clipped to ``max_force``, so a hand weaker
than the base's sliding friction can never drag the object, and a stronger one drags it when the
waypoints leave the link's true motion. Units: metres, seconds, newtons.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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


def drag_link(world: CabinetWorld, link_name: str, point: np.ndarray, waypoints: np.ndarray,
              config: DragConfig = DragConfig(), joint_index: int | None = None) -> np.ndarray:
    """Drag ``link_name`` at world ``point`` (3,) through ``waypoints`` (T, 3); returns the anchor's final
    world position (3,). ``joint_index`` (into ``world.joint_names``) enables ``stop_at_limit``."""
    link = world.links[link_name]
    local = np.linalg.inv(link.entity_pose.to_transformation_matrix()) @ np.r_[point, 1.0]
    path = np.concatenate([np.asarray(point, float)[None], np.asarray(waypoints, float).reshape(-1, 3)])
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    total = float(lengths.sum())
    dt = world.config.timestep
    move_steps = max(1, int(np.ceil(total / config.speed / dt)))
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    q0 = world.get_joint_positions()[joint_index] if joint_index is not None else None
    lower, upper = (world.lower[joint_index], world.upper[joint_index]) if joint_index is not None else (0, 0)
    target, stopped = path[0], False
    for step in range(move_steps + int(config.settle / dt)):
        if step < move_steps and not stopped:
            s = total * (step + 1) / move_steps
            seg = min(int(np.searchsorted(arc, s, side="right")) - 1, len(lengths) - 1)
            frac = (s - arc[seg]) / max(lengths[seg], 1e-12)
            target = path[seg] + min(frac, 1.0) * (path[seg + 1] - path[seg])
            if config.stop_at_limit and joint_index is not None:
                q = world.get_joint_positions()[joint_index]
                stopped = abs(q - q0) > 1e-3 and (q >= upper - 1e-3 or q <= lower + 1e-3)
        pose = link.entity_pose.to_transformation_matrix()
        anchor = (pose @ local)[:3]
        velocity = link.get_linear_velocity() + np.cross(link.get_angular_velocity(), anchor - pose[:3, 3])
        force = config.stiffness * (target - anchor) - config.damping * velocity
        norm = np.linalg.norm(force)
        if norm > config.max_force:
            force *= config.max_force / norm
        link.add_force_at_point(force, anchor)
        world.scene.step()
    return (link.entity_pose.to_transformation_matrix() @ local)[:3]
