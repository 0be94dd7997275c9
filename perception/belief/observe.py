"""What the robot sees of a ``CabinetWorld`` for the belief stage, and the truth the coverage is scored on.

The object is observed at rest (every joint at its lower limit, i.e. closed) from V head-camera views.
"""
from __future__ import annotations

import numpy as np

from perception.assets.kinematics import joint_axes
from perception.belief.coverage import TrueJoint
from perception.world.camera import Frame, HeadCamera
from perception.world.scene import CabinetWorld
from perception.world.views import object_bounds, sample_view


def capture_views(world: CabinetWorld, camera: HeadCamera, num_views: int, rng: np.random.Generator,
                  keep_current: bool = False) -> list[Frame]:
    """``num_views`` frames of the closed object from poses drawn by ``views.sample_view``.

    keep_current: view 0 is the camera's current pose (the robot's head as it is) and the camera is put back
    there afterwards; otherwise every view is drawn and the camera is left at the last one.
    """
    world.set_joint_positions(world.lower)
    bounds = object_bounds(world)
    frames = []
    if keep_current and num_views > 0:
        home = camera.camera.entity.get_pose()
        frames.append(camera.capture())
        frames += capture_views(world, camera, num_views - 1, rng)
        camera.set_pose(home)
        return frames
    for _ in range(num_views):
        camera.set_pose(sample_view(world, camera.config, rng, bounds))
        frames.append(camera.capture())
    return frames


def true_joints(world: CabinetWorld) -> list[TrueJoint]:
    """Each movable joint of the object at its current pose (world frame), with its child's entity id."""
    axes = joint_axes(world.desc, world.get_joint_positions(), world.base_pose())
    entity = {name: sid for sid, name in world.segmentation_ids().items()}
    out = []
    for joint in world.desc.movable_joints:
        origin, axis = axes[joint.name]
        kind = "revolute" if joint.type == "continuous" else joint.type
        out.append(TrueJoint(joint.child, joint.name, kind, np.asarray(axis, np.float64),
                             np.asarray(origin, np.float64), int(entity[joint.child])))
    return out
