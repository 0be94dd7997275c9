"""The controllers every executor shares (``controllers.drag_plan``), the kinematic backend's rigid-grasp carry,
and the rigid grasp's rotation helpers; no SAPIEN scene (the ``cabinet_belief`` fixture of tests/conftest.py)."""
from __future__ import annotations

import numpy as np
import pytest

from perception.world.gripper import DragConfig, _exp, _rotvec
from robot.controllers import drag_plan
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP
from robot.kinematics import PRISMATIC, REVOLUTE, Joint, deviation, rotation


@pytest.fixture
def domain(cabinet_belief) -> ManipulationPOMDP:
    return ManipulationPOMDP(cabinet_belief(), ManipulationConfig())


def test_open_plans_follow_the_hypothesis_with_a_stiff_rigid_hand(domain):
    cfg, model = domain.config, domain.model
    plan = drag_plan(model, cfg, "OpenDrawer", 0, (model.controller_param(PRISMATIC, 0, 1),), lambda p: p)
    joint = model.joints[1][0]
    assert len(plan.waypoints) == cfg.trajectory_points
    assert np.allclose(plan.waypoints[-1], plan.point + joint.upper * joint.axis)
    assert np.allclose(plan.rotations, np.eye(3))  # a drawer does not turn
    assert (plan.hand.stiffness, plan.hand.max_force, plan.hand.rotational_stiffness, plan.hand.stop_at_limit) == \
        (cfg.open_stiffness, cfg.open_force, cfg.open_rotational_stiffness, True)
    plan = drag_plan(model, cfg, "OpenDoor", 0, (model.controller_param(REVOLUTE, 0, 2),), lambda p: p)
    door = model.joints[2][0]
    moved = np.einsum("tij,j->ti", plan.rotations, plan.point - door.origin) + door.origin
    assert np.allclose(moved, plan.waypoints)  # the orientation turns with the point, about the hypothesis' hinge
    assert np.allclose(plan.rotations[-1], rotation(door.axis, door.upper))


def test_pull_plans_keep_the_compliant_point_grasp(domain):
    plan = drag_plan(domain.model, domain.config, "PullH", 0, (0.5, 0.5), lambda p: p)
    assert plan.rotations is None and plan.hand == DragConfig(max_force=domain.config.pull_force)
    assert np.linalg.norm(plan.waypoints[0] - plan.point) == pytest.approx(domain.config.pull_distance)
    with pytest.raises(ValueError, match="controller"):
        drag_plan(domain.model, domain.config, "Wiggle", 0, (0.5, 0.5), lambda p: p)


def test_rigid_grasp_carries_the_base_by_the_rotation_the_joint_cannot_follow():
    """A true drawer commanded to turn by 90 degrees about a vertical axis through the grasp point, without
    moving it: the base centre 0.4 m behind the grasp is carried along a quarter circle (0.4 * sqrt(2))."""
    drawer = Joint(PRISMATIC, np.array([-1.0, 0.0, 0.0]), np.zeros(3), 0.0, 0.3)
    point, centre = np.zeros(3), np.array([0.4, 0.0, 0.0])
    turn = rotation(np.array([0.0, 0.0, 1.0]), np.linspace(0.0, np.pi / 2, 7)[1:])
    gap, value = deviation(drawer, 0.0, point, np.zeros((6, 3)), rotations=turn, centre=centre)
    assert gap == pytest.approx(0.4 * np.sqrt(2)) and value == 0.0
    # with the point grasp (no rotations) the same motion deviates nothing
    assert deviation(drawer, 0.0, point, np.zeros((6, 3)))[0] == 0.0
    # a translation the drawer cannot follow moves the base by exactly that much, rotation or not
    side = np.array([[0.0, 0.1, 0.0]])
    assert deviation(drawer, 0.0, point, side, rotations=np.eye(3)[None], centre=centre)[0] == pytest.approx(0.1)


def test_rotvec_and_exp_are_inverse():
    rng = np.random.default_rng(0)
    for v in [rng.normal(size=3) for _ in range(5)] + [np.array([1e-8, 0.0, 0.0]), np.array([np.pi - 1e-6, 0, 0])]:
        assert np.allclose(_exp(_rotvec(_exp(v))), _exp(v), atol=1e-6)
    assert _exp(np.zeros((4, 3))).shape == (4, 3, 3)
