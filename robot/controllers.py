"""What each manipulation controller does with the hand: grasp point, waypoints and hand gains of one action.

One function (``drag_plan``) serves every executor, so the judge (SAPIEN, true object), the physics backend
(a particle as an articulation) and the kinematic backend (analytic) all execute the same motion:

- ``PullH`` / ``PullV`` / ``Push`` with face coordinates (u, v): grasp the link at that cell of its front
  face and drag the point ``pull_distance`` m along the face normal made horizontal / straight down / into
  the face, with the compliant hand (``DragConfig``'s 2000 N/m spring, ``pull_force`` N).
- ``OpenDrawer`` / ``OpenDoor`` with u in [0, 1): grasp the link's default point and move it along the
  trajectory of the hypothesis ``u`` selects, from where that hypothesis says the link starts to its upper
  limit (``trajectory_points`` waypoints), the link's orientation turning with the hypothesis, with the stiff
  arm holding the handle rigidly (``open_stiffness`` N/m, ``open_force`` N, ``open_rotational_stiffness``
  N m/rad, ``open_torque`` N m) as a guarded move (it stops once the true joint reaches a limit it moved
  towards).

World frame, metres, radians, newtons.
"""
from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np

from perception.world.gripper import DragConfig
from robot.config import ManipulationConfig
from robot.kinematics import PRISMATIC, REVOLUTE, move_along, rotations_along
from robot.model import ArticulatedModel

PULLS = ("PullH", "PullV", "Push")
OPENS = {"OpenDrawer": PRISMATIC, "OpenDoor": REVOLUTE}


class DragPlan(NamedTuple):
    """One action's motion: ``point`` (3,) the grasp point now, ``waypoints`` (T, 3) where the hand drags it,
    ``hand`` the gripper's gains, force limit and guard, ``rotations`` (T, 3, 3) the link's world-frame
    rotation at each waypoint relative to the grasp (Opens: the hypothesis' own; pulls: None, the hand lets
    the link turn)."""

    point: np.ndarray
    waypoints: np.ndarray
    hand: DragConfig
    rotations: np.ndarray | None = None


def pull_direction(controller: str, normal: np.ndarray) -> np.ndarray:
    """(3,) unit direction of a pull ``controller`` on a link whose front face has outward ``normal`` (3,)."""
    if controller == "PullH":
        return np.array([normal[0], normal[1], 0.0]) / max(float(np.linalg.norm(normal[:2])), 1e-9)
    if controller == "PullV":
        return np.array([0.0, 0.0, -1.0])
    if controller == "Push":
        return -np.asarray(normal, np.float64)
    raise ValueError(f"pull_direction: unknown controller {controller!r}, expected one of {PULLS} or {tuple(OPENS)}")


def open_hand(config: ManipulationConfig) -> DragConfig:
    """The Open controllers' stiff, strong arm holding the handle rigidly (a guarded move)."""
    return DragConfig(stiffness=config.open_stiffness, damping=config.open_damping, max_force=config.open_force,
                      stop_at_limit=True, rotational_stiffness=config.open_rotational_stiffness,
                      rotational_damping=config.open_rotational_damping, max_torque=config.open_torque)


def pull_hand(config: ManipulationConfig) -> DragConfig:
    """The pulls' compliant hand: ``DragConfig``'s default spring, limited to ``pull_force``."""
    return DragConfig(max_force=config.pull_force)


def drag_plan(model: ArticulatedModel, config: ManipulationConfig, controller: str, link: int, params: tuple,
              locate: Callable[[np.ndarray], np.ndarray]) -> DragPlan:
    """The motion of ``controller`` on candidate ``link`` with ``params``; ``locate`` maps a point observed on
    ``link`` in the belief's first view (3,) to where it is now (the executor's own link motion)."""
    if controller in OPENS:
        point = np.asarray(locate(model.default_grasp[link]), np.float64)
        j, plan = model.controller_joint(OPENS[controller], link, params[0])
        start = model.current[j, link] if j >= 0 else plan.lower  # the controller assumes it starts closed
        stroke = np.linspace(0.0, max(plan.upper - start, 0.0), config.trajectory_points + 1)[1:]
        return DragPlan(point, move_along(plan, stroke, point), open_hand(config), rotations_along(plan, stroke))
    direction = pull_direction(controller, model.normals[link])
    point = np.asarray(locate(model.grasp_point(link, params[0], params[1])), np.float64)
    return DragPlan(point, (point + config.pull_distance * direction)[None], pull_hand(config))
