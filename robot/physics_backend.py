"""The physics dynamics backend: a particle's kinematic hypothesis built as a SAPIEN articulation, driven by
the judge's own gripper and controllers (``controllers.drag_plan``).

For particle i of a ``KinematicBelief`` the articulation is: a FREE base (a box over the belief's body
points -- ``base_geometry.base_box`` -- in the object's front frame, ``ManipulationConfig.base_mass`` kg,
friction ``base_friction``) standing on a static table whose top is the lowest observed point; and one
child link per candidate link (a box over its segment points, ``ManipulationConfig.part_thickness`` deep, of
``part_density``: ``ArticulatedModel.link_inertial``, as the kinematic backend weighs it) on the hypothesised
joint (prismatic / revolute with its limits, welded when the particle says fixed; held by the world's drive,
``kinematics.holding_limit`` of ``ManipulationConfig.hold_force``). Child links collide with
nothing (no child-base, child-child or child-table contact): only the base touches the table, so what
the hand cannot move along the joint goes into the base through the joint, as in the kinematic backend.

``outcome(i, q, controller, link, params)`` restores particle i's scene (PhysX pack/unpack; built once and
cached), sets the joint values ``q`` and runs ``perception.world.gripper.drag_link`` with the grasp point,
waypoints, rotations, hand and guard of ``controllers.drag_plan``, as ``judge.SapienJudge`` does. World
frame, metres, radians, newtons. The stiff Open arm needs the 1/240 s step: at 1/60 s it is unstable
(docs/results.md).
No render system: these scenes have no cameras and no visuals.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from perception.world.articulation import axis_frame
from perception.world.gripper import drag_link
from robot.base_geometry import MIN_BASE_DEPTH, base_box
from robot.config import ManipulationConfig
from robot.controllers import drag_plan
from robot.kinematics import FIXED, PRISMATIC, REVOLUTE, holding_limit, move
from robot.model import ArticulatedModel


@dataclass(frozen=True)
class PhysicsBackendConfig:
    """How a hypothesis becomes a SAPIEN scene (the hand is ``controllers.drag_plan``'s, as the judge's)."""

    timestep: float = 1 / 240
    """Physics step, s (the judge's ``SceneConfig.timestep``)."""
    min_base_depth: float = MIN_BASE_DEPTH
    """Smallest depth of the base box behind its front, m (a single view may see only the front)."""
    joint_friction: float = 0.05
    """PhysX joint friction coefficient (the judge's ``SceneConfig.joint_friction``)."""
    hold_stiffness: float = 1.0e4
    """Stiffness of the drive holding each joint at its set value (``SceneConfig.hold_stiffness``)."""
    hold_damping: float = 50.0
    """Damping of the holding drive (``SceneConfig.hold_damping``)."""


def _pose(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, position
    return out


def _joint_motion(kind: int, q: float) -> np.ndarray:
    """(4, 4) motion of a SAPIEN joint frame (axis = x) at value ``q``."""
    out = np.eye(4)
    if kind == PRISMATIC:
        out[0, 3] = q
    elif kind == REVOLUTE:
        c, s = np.cos(q), np.sin(q)
        out[1:3, 1:3] = [[c, -s], [s, c]]
    return out


def _box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    x, y, z = size
    return mass / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])


class HypothesisWorld:
    """One particle's articulation on a table; quacks like ``CabinetWorld`` for ``drag_link`` (``scene``,
    ``config.timestep``, ``links`` by name ``link_<k>``, ``lower`` / ``upper`` / ``get_joint_positions``
    over the K candidate links, a welded link keeping the value it was set to)."""

    def __init__(self, model: ArticulatedModel, particle: int, config: ManipulationConfig,
                 physics: PhysicsBackendConfig):
        self.config, self.model = physics, model
        joints = model.joints[particle]
        self.kinds = [j.kind for j in joints]
        self.lower = np.array([j.lower if j.kind != FIXED else 0.0 for j in joints])
        self.upper = np.array([j.upper if j.kind != FIXED else 0.0 for j in joints])
        self.current = model.current[particle].copy()
        self.scene = sapien.Scene([sapien.physx.PhysxCpuSystem()])
        self.scene.set_timestep(physics.timestep)
        material = sapien.physx.PhysxMaterial(config.base_friction, config.base_friction, 0.0)
        base_pose, half, table_top = base_box(model, physics.min_base_depth)
        self._add_table(material, base_pose, half, table_top)
        builder = self.scene.create_articulation_builder()
        base = builder.create_link_builder()
        base.set_name("base")
        base.add_box_collision(sapien.Pose(), half, material=material)
        masses = [max(model.link_inertial(k, config.part_density, config.part_thickness)[0], 0.01)  # > 0 for PhysX
                  for k in range(model.num_links)]
        base_mass = max(config.base_mass - sum(masses), 0.1 * config.base_mass)
        base.set_mass_and_inertia(base_mass, sapien.Pose(), _box_inertia(base_mass, 2 * half))
        base.set_joint_properties("undefined", [], sapien.Pose(), sapien.Pose())
        limits = []
        for k, joint in enumerate(joints):
            frame = _pose(axis_frame(joint.axis)[:3, :3], joint.origin)  # world pose of the joint frame
            lb = builder.create_link_builder(base)
            lb.set_name(f"link_{k}")
            lb.set_joint_name(f"joint_{k}")
            lb.collision_groups = [0, 0, 0, 0]  # collides with nothing: the joint alone couples it to the base
            face, size = self._link_box(model, k, config.part_thickness)
            local = np.linalg.inv(frame @ _joint_motion(joint.kind, self.current[k])) @ face
            lb.add_box_collision(sapien.Pose(local), size / 2, material=material)
            lb.set_mass_and_inertia(masses[k], sapien.Pose(local), _box_inertia(masses[k], size))
            kind = {PRISMATIC: "prismatic", REVOLUTE: "revolute_unwrapped", FIXED: "fixed"}[joint.kind]
            lb.set_joint_properties(kind, [] if joint.kind == FIXED else [[joint.lower, joint.upper]],
                                    sapien.Pose(np.linalg.inv(base_pose) @ frame), sapien.Pose(),
                                    physics.joint_friction, 0.0)
            limits.append(holding_limit(joint, masses[k], face[:3, 3], config.hold_force, config.hold_gravity_factor))
        self.articulation = builder.build()
        self.articulation.set_root_pose(sapien.Pose(base_pose))
        self.links = {link.name: link for link in self.articulation.get_links()}
        self._active = [k for k in range(model.num_links) if self.kinds[k] != FIXED]
        by_name = {j.name: j for j in self.articulation.get_active_joints()}
        self._sapien_order = [int(j.name.split("_")[1]) for j in self.articulation.get_active_joints()]
        self._drives = [(by_name[f"joint_{k}"], limits[k]) for k in self._active]
        self.set_joint_positions(self.current)
        self.rest_base = base_pose[:3, 3].copy()
        self.rest_state = self.scene.physx_system.pack()

    # --- geometry ----------------------------------------------------------------------------------
    @staticmethod
    def _link_box(model: ArticulatedModel, k: int, thickness: float) -> tuple[np.ndarray, np.ndarray]:
        """World pose (4, 4) and full size (3,) of candidate link ``k``'s box (rows of its face frame)."""
        corners = model.keypoints[k]
        normal = model.normals[k]
        centre = corners.mean(axis=0) - 0.5 * thickness * normal  # the face is the box's front
        pts = model.belief.points[model.belief.segments[k]]
        _, _, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
        u = vt[0]
        w = np.cross(normal, u)
        rot = np.stack([u, w, normal], axis=1)
        if np.linalg.det(rot) < 0:
            rot[:, 1] = -rot[:, 1]
        ext = (corners - corners.mean(axis=0)) @ rot
        size = np.maximum(ext.max(axis=0) - ext.min(axis=0), 1e-3)
        size[2] = thickness
        return _pose(rot, centre), size

    def _add_table(self, material, base_pose: np.ndarray, half: np.ndarray, top: float) -> None:
        builder = self.scene.create_actor_builder()
        size = np.array([2.0, 2.0, 0.1]) + 2 * np.r_[np.abs(base_pose[:2, :2]) @ half[:2], 0.0]
        builder.add_box_collision(sapien.Pose(), size / 2, material=material)
        builder.set_initial_pose(sapien.Pose([base_pose[0, 3], base_pose[1, 3], top - size[2] / 2]))
        builder.build_static(name="table")

    # --- state -------------------------------------------------------------------------------------
    def get_joint_positions(self) -> np.ndarray:
        """(K,) joint values of the candidate links (a welded link: the value it was set to)."""
        out = self._fixed_values.copy()
        qpos = self.articulation.get_qpos()
        for slot, k in enumerate(self._sapien_order):
            out[k] = qpos[slot]
        return out

    def set_joint_positions(self, q: np.ndarray) -> None:
        """Set (K,) joint values (clipped to the limits), zero velocities, hold them with the drives."""
        q = np.clip(np.asarray(q, np.float64), self.lower, self.upper)
        self._fixed_values = np.where(np.array(self.kinds) == FIXED, np.asarray(q, np.float64), 0.0)
        if self._sapien_order:
            self.articulation.set_qpos(np.array([q[k] for k in self._sapien_order], np.float32))
            self.articulation.set_qvel(np.zeros(len(self._sapien_order), np.float32))
        for (joint, limit), k in zip(self._drives, self._active):
            joint.set_drive_properties(self.config.hold_stiffness, self.config.hold_damping, limit, "force")
            joint.set_drive_target(float(q[k]))

    def reset(self, q: np.ndarray) -> None:
        """Base back where it was built, at rest, joints at ``q`` (K,)."""
        self.scene.physx_system.unpack(self.rest_state)
        self.set_joint_positions(q)

    def base_displacement(self) -> float:
        """Distance (m) the base origin moved since ``reset``."""
        return float(np.linalg.norm(self.articulation.get_root_pose().p - self.rest_base))


class PhysicsBackend:
    """``outcome`` of pulls and Open controllers simulated on each particle's own articulation."""

    def __init__(self, model: ArticulatedModel, config: ManipulationConfig,
                 physics: PhysicsBackendConfig = PhysicsBackendConfig()):
        self.model, self.config, self.physics = model, config, physics
        self._worlds: dict[int, HypothesisWorld] = {}

    def world(self, i: int) -> HypothesisWorld:
        """Particle ``i``'s scene, built on first use."""
        if i not in self._worlds:
            self._worlds[i] = HypothesisWorld(self.model, i, self.config, self.physics)
        return self._worlds[i]

    def outcome(self, i: int, q: tuple, controller: str, link: int, params: tuple) -> tuple[float, float]:
        """(new value of ``link``'s joint in hypothesis ``i`` (m or rad), base displacement (m)) after the
        pull or Open ``controller`` with ``params``, from joint values ``q`` (K,) and the base at rest."""
        world = self.world(i)
        world.reset(np.asarray(q, np.float64))
        joint = self.model.joints[i][link]
        shift = q[link] - self.model.current[i, link]
        plan = drag_plan(self.model, self.config, controller, link, params, lambda p: move(joint, shift, p[None])[0])
        drag_link(world, f"link_{link}", plan.point, plan.waypoints, plan.hand, None if joint.kind == FIXED else link,
                  plan.rotations)
        return float(world.get_joint_positions()[link]), world.base_displacement()
