"""ManiSkill3 env ``ArticulatedCabinet-v0``: one of our objects on a table in front of a bundled robot.

Task sheet
- State: robot qpos/qvel, the object's joint values and base pose (free base on a static table).
- Actions: the chosen robot's controller (default ``pd_joint_pos``).
- Observations: ManiSkill's ``obs_mode`` (``state`` is cheapest on the CPU; ``rgbd`` adds the
  ``base_camera`` looking at the object) plus ``extra.object_qpos``.
- Reward: 0 (sparse success / fail flags only; the planner's domains define their own reward).
- Termination: ``fail`` when the base moved more than 0.1 m (the paper's Open Drawer/Door rule);
  ``success`` when the joint ``target_joint`` is opened past ``success_fraction`` of its range.
- Randomization: the object comes from ``object_folder`` (a PartNet-Mobility folder) or is generated
  from ``family``/``object_seed``; it always starts closed, placed by its bounding box on the table.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import sapien
import torch
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.building.ground import build_ground
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs.pose import Pose

from perception.assets.generator import generate_object
from perception.assets.layout import GeneratorConfig
from perception.assets.loader import load_partnet_mobility
from perception.world.articulation import build_articulation
from perception.world.scene import CabinetWorld, SceneConfig

ROBOT_STANDOFF = {"panda": 0.65, "fetch": 0.9}  # metres in front of the table edge (-x)


@register_env("ArticulatedCabinet-v0", max_episode_steps=200)
class ArticulatedCabinetEnv(BaseEnv):
    """See the module task sheet."""

    SUPPORTED_ROBOTS = ["panda", "fetch"]

    def __init__(self, *args, robot_uids: str = "panda", object_folder: str | None = None, family: str = "drawers",
                 object_seed: int = 0, density: float = 250.0, target_joint: int = 0, success_fraction: float = 0.9,
                 **kwargs):
        if object_folder is None:
            cache = Path(tempfile.gettempdir()) / "strug_maniskill_objects"
            object_folder = generate_object(GeneratorConfig(family=family), object_seed, cache)
        self.desc = load_partnet_mobility(object_folder)
        # The placement (base pose, table size) comes from our own physics-only world, so both agree.
        layout = CabinetWorld(self.desc, SceneConfig(density=density, render=False))
        self._base = layout.base_pose()
        self._table_half = np.array(layout.table.find_component_by_type(sapien.physx.PhysxRigidStaticComponent)
                                    .get_collision_shapes()[0].half_size)
        self.density, self.target_joint, self.success_fraction = density, target_joint, success_fraction
        super().__init__(*args, robot_uids=robot_uids, **kwargs)

    @property
    def _default_sensor_configs(self):
        eye, target = [-1.4, 0.0, 1.4], self._base[:3, 3].tolist()
        return [CameraConfig("base_camera", sapien_utils.look_at(eye, target), 128, 128, np.pi / 3, 0.05, 10.0)]

    @property
    def _default_human_render_camera_configs(self):
        return CameraConfig("render_camera", sapien_utils.look_at([-1.8, -1.0, 1.6], self._base[:3, 3].tolist()),
                            256, 256, 1.0, 0.05, 10.0)

    def _load_agent(self, options: dict):
        x = -self._table_half[0] - ROBOT_STANDOFF.get(self.robot_uids, 0.5)
        self._robot_pose = sapien.Pose(p=[x, 0.0, 0.0])
        super()._load_agent(options, self._robot_pose)

    def _load_scene(self, options: dict):
        build_ground(self.scene)
        builder = self.scene.create_actor_builder()
        pose = sapien.Pose([0.0, 0.0, self._table_half[2]])
        builder.add_box_collision(pose, self._table_half)
        builder.add_box_visual(pose, self._table_half, material=sapien.render.RenderMaterial(base_color=[0.55, 0.4, 0.3, 1]))
        builder.initial_pose = sapien.Pose()
        self.table = builder.build_static(name="table")
        material = sapien.physx.PhysxMaterial(0.5, 0.5, 0.0)
        self.cabinet = build_articulation(self.scene, self.desc, self.density, material, name="cabinet",
                                          initial_pose=sapien.Pose(self._base))
        self._rest_p = torch.tensor(self._base[:3, 3], dtype=torch.float32)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        """Reset every simulated quantity that a step reads, to constants: the cabinet's root pose and
        velocities, its joint positions, velocities and forces, and the robot's root pose, joints and forces
        and drive targets (ManiSkill's ``reset`` then resets the controller's). A root pose read back from the
        simulation drifts by ~1e-8 m per episode, so poses are set from the values they were loaded with."""
        cabinet = self.cabinet
        cabinet.set_pose(Pose.create(sapien.Pose(self._base)))
        cabinet.set_root_linear_velocity(torch.zeros(3, device=self.device))
        cabinet.set_root_angular_velocity(torch.zeros(3, device=self.device))
        cabinet.set_qpos(cabinet.qlimits[..., 0])
        cabinet.set_qvel(torch.zeros_like(cabinet.qvel))
        cabinet.set_qf(torch.zeros_like(cabinet.qvel))
        robot = self.agent.robot
        robot.set_pose(Pose.create(self._robot_pose))
        self.agent.reset(torch.as_tensor(self.agent.keyframes["rest"].qpos, dtype=torch.float32, device=self.device))
        # The drives keep the last episode's targets until an action sets them: ``step(None)`` holds the rest pose.
        robot.set_joint_drive_targets(robot.qpos, robot.active_joints)
        robot.set_joint_drive_velocity_targets(torch.zeros_like(robot.qvel), robot.active_joints)

    def evaluate(self) -> dict:
        displacement = torch.linalg.norm(self.cabinet.pose.p - self._rest_p.to(self.cabinet.pose.p.device), dim=-1)
        qpos, limits = self.cabinet.qpos, self.cabinet.qlimits
        if qpos.shape[-1] > self.target_joint:
            j = self.target_joint
            opened = (qpos[:, j] - limits[:, j, 0]) / (limits[:, j, 1] - limits[:, j, 0]).clamp(min=1e-6)
            success = opened > self.success_fraction
        else:
            success = torch.zeros_like(displacement, dtype=torch.bool)
        return {"success": success, "fail": displacement > 0.1, "base_displacement": displacement}

    def _get_obs_extra(self, info: dict) -> dict:
        return {"object_qpos": self.cabinet.qpos}

    def compute_dense_reward(self, obs, action, info: dict):
        return torch.zeros(self.num_envs, device=self.device)

    def compute_normalized_dense_reward(self, obs, action, info: dict):
        return self.compute_dense_reward(obs, action, info)
