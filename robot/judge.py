"""The world an episode is judged in: SAPIEN physics with the TRUE object, driven by the domain's actions.

The robot is a floating force-limited gripper (``perception.world.gripper``), as Where2Act uses: it acts
exactly where the controllers say, so outcomes depend on the kinematic model and not on an arm's reach.
What each action does with it (grasp point, waypoints, gains) is ``controllers.drag_plan``, shared with the
physics backend: pulls are a compliant 2000 N/m spring, Opens a stiff arm holding the handle rigidly.
The small object to put away is symbolic: Pick always succeeds; Place succeeds when the true target link
is open by ``open_fraction`` of its range (shelf: always). A candidate link of the belief is mapped to the
true link most of its points land on in the belief's first view (segmentation); a grasp point keeps its
place on the true link it was on, so the hand finds the handle again after the link moved.
Observations after pulls and Open controllers are world-frame point clouds of the execution camera with
the table removed; the outcome the task is scored on is the base's motion and the true joint values.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from perception.observation.visibility import PinholeCamera
from perception.world.camera import CameraConfig, Frame, HeadCamera
from perception.world.gripper import drag_link
from perception.world.scene import CabinetWorld, SceneConfig
from robot.controllers import drag_plan
from robot.domain import ManipulationPOMDP


JUDGE_SCENE = SceneConfig(hold_force_limit=0.5)
"""The world judged episodes run in: ``SceneConfig``'s defaults (the render stage's world) but holding drives
of 0.5 N / N m (flaps: 1.5x their gravity load): weak enough that a hand turning a true door about its hinge
beats the drive before it slides a light cabinet, strong enough that open parts stay where they are left
(measured against the default 5 N m: docs/results.md)."""


def camera_pose(extrinsics: np.ndarray) -> sapien.Pose:
    """SAPIEN camera pose (x forward, y left, z up) of a world -> OpenCV camera ``extrinsics`` (4, 4)."""
    cam_to_world = np.linalg.inv(extrinsics)
    mat = np.eye(4)
    mat[:3, 0], mat[:3, 1], mat[:3, 2] = cam_to_world[:3, 2], -cam_to_world[:3, 0], -cam_to_world[:3, 1]
    mat[:3, 3] = cam_to_world[:3, 3]
    return sapien.Pose(mat)


def candidate_link_names(world: CabinetWorld, frame: Frame, belief) -> list[str]:
    """Per candidate link of ``belief``, the true link most of its points project onto in ``frame``
    (segmentation); the root link when none does."""
    ids = frame.entity_ids
    names = world.segmentation_ids()
    rows, cols, z = PinholeCamera.from_frame(frame).project(belief.points)
    inside = (z > 0) & (rows >= 0) & (rows < ids.shape[0]) & (cols >= 0) & (cols < ids.shape[1])
    root = world.articulation.get_root().name
    out = []
    for seg in belief.segments:
        hit = [names.get(int(i)) for i in ids[rows[seg & inside], cols[seg & inside]]]
        hit = [h for h in hit if h is not None]
        out.append(max(sorted(set(hit)), key=hit.count) if hit else root)  # sorted: ties never hash-ordered
    return out


def object_cloud(frame: Frame, table_top: float, margin: float = 0.005) -> np.ndarray:
    """(N, 3) float64 world points of ``frame`` above the table top (the object), metres."""
    points, _ = frame.points_world()
    return points[points[:, 2] > table_top + margin].astype(np.float64)


@dataclass
class Outcome:
    """What one executed action did in the true world."""

    observation: tuple
    reward: float
    done: bool
    base_displacement: float
    joint_positions: np.ndarray
    frame: Frame | None


class SapienJudge:
    """Executes ``domain``'s actions on ``world`` (the true object), seen by the belief's first camera."""

    def __init__(self, world: CabinetWorld, domain: ManipulationPOMDP, target_link_name: str | None):
        self.world, self.domain, self.cfg = world, domain, domain.config
        belief = domain.model.belief
        height, width = belief.image_size
        fovy = 2 * np.degrees(np.arctan(height / 2 / belief.intrinsics[0][1, 1]))
        self.camera = HeadCamera(world.scene, CameraConfig(width=width, height=height, fovy_deg=float(fovy)), "judge")
        self.camera.set_pose(camera_pose(belief.extrinsics[0]))
        self.target_link_name = target_link_name
        self.first = self.camera.capture()
        self.link_of = candidate_link_names(world, self.first, belief)
        self.rest = {name: pose for name, pose in world.link_poses().items()}
        self.held = False

    def _current(self, link_name: str, point: np.ndarray) -> np.ndarray:
        """Where a point that lay on ``link_name`` in the first view is now (world)."""
        now = self.world.link_poses()[link_name]
        return (now @ np.linalg.inv(self.rest[link_name]) @ np.r_[point, 1.0])[:3]

    def target_open(self) -> bool:
        """Whether the true target compartment can take the object now (the task's success rule)."""
        task = self.domain.task
        if not task.has_target or self.target_link_name is None:
            return not task.has_target
        j = [jt.child for jt in self.world.desc.movable_joints].index(self.target_link_name)
        lo, hi = self.world.lower[j], self.world.upper[j]
        return bool(task.target_open(self.world.get_joint_positions()[j], lo, hi, self.cfg.open_fraction))

    def execute(self, action: tuple) -> Outcome:
        """Run ``action`` in physics; the observation is a cloud after pulls / Opens, else symbolic."""
        name = action[0]
        if name in ("Pick", "Place"):
            reward, done, obs = 0.0, False, ("held",)
            if name == "Pick":
                self.held = True
            elif self.held and self.target_open():
                reward, done, obs, self.held = 10.0, True, ("placed",), False
            else:
                obs = ("blocked",)
            return Outcome(obs, reward, done, self.world.base_displacement(), self.world.get_joint_positions(), None)
        controller, link = name.split(":")
        link = int(link)
        self._drag(controller, link, action[1:])
        base = self.world.base_displacement()
        frame = self.camera.capture()
        if base > self.cfg.base_limit:
            return Outcome(("dragged",), -10.0, True, base, self.world.get_joint_positions(), frame)
        cloud = object_cloud(frame, self.world.table_top)
        return Outcome(("cloud", cloud), 0.0, False, base, self.world.get_joint_positions(), frame)

    def _drag(self, controller: str, link: int, params: tuple) -> None:
        true_link = self.link_of[link]
        joints = [jt.child for jt in self.world.desc.movable_joints]
        plan = drag_plan(self.domain.model, self.cfg, controller, link, params,
                         lambda p: self._current(true_link, p))
        drag_link(self.world, true_link, plan.point, plan.waypoints, plan.hand,
                  joints.index(true_link) if true_link in joints else None, plan.rotations)
        # The hand lets go: the parts stay where they were moved (friction), so the holding drives take
        # the new joint values as their targets instead of pulling the parts back to the old ones.
        self.world.set_joint_positions(self.world.get_joint_positions())
        self.world.step(int(0.25 / self.world.config.timestep))
