"""The dynamics backends against the judge (SAPIEN on the TRUE object), issue 7 section 1.

Judge tests render (the judge's camera, the oracle belief's view) and skip without a SAPIEN render device;
the physics backend itself needs no renderer. Numbers quoted below were measured with the default
``ManipulationConfig`` (Opens: a rigid grasp, 10000 N/m / 300 N and 300 N m/rad / 80 N m; pulls: the
2000 N/m / 30 N spring) in the judge's world ``judge.JUDGE_SCENE`` (holding drives 0.5 N / N m).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from benchmarks.studies.backend_cases import Case, fixed_cases, judged_object, run_case
from perception.assets import load_partnet_mobility
from perception.world.scene import CabinetWorld
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP
from robot.judge import JUDGE_SCENE
from robot.kinematics import PRISMATIC, REVOLUTE, Joint, holding_limit
from robot.physics_backend import PhysicsBackend

pytestmark = pytest.mark.slow  # SAPIEN-judged actions and physics-backend episodes

LIMIT = ManipulationConfig().base_limit
TILTS = (45.0, 90.0)
"""Particles 1 and 2 of the test beliefs: the truth tilted by +45 and -90 degrees; particle 3 type-flipped."""


@pytest.fixture(scope="module")
def objects_root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("manipulation_objects")


@pytest.fixture(scope="module")
def drawer(objects_root, renderer):
    """drawers seed 2: two drawers of 0.29 m travel on an 8.6 kg cabinet."""
    return judged_object("drawers", 2, objects_root, tilts_deg=TILTS)


@pytest.fixture(scope="module")
def door(objects_root, renderer):
    """doors seed 2: four flap/side doors on a 5.6 kg cabinet."""
    return judged_object("doors", 2, objects_root, tilts_deg=TILTS)


def open_case(obj, particle: int, link: int = 0) -> Case:
    kind = obj.domain.model.joints[particle][link].kind
    name = "OpenDrawer" if kind == PRISMATIC else "OpenDoor"
    return Case((f"{name}:{link}", obj.domain.model.controller_param(kind, link, particle)), link,
                f"{name}:{obj.particle_names[particle]}")


def judge_execute(obj, case: Case):
    obj.world.scene.physx_system.unpack(obj.rest_state)
    return obj.judge.execute(case.action)


def test_judge_wrong_axis_open_drags_base_and_fails(drawer, door):
    out = judge_execute(drawer, open_case(drawer, 2))  # a true drawer opened sideways (90 degrees off)
    assert out.base_displacement > LIMIT and out.reward == -10.0 and out.done and out.observation == ("dragged",)
    out = judge_execute(door, open_case(door, 3))  # a true door opened as a drawer along its face normal
    assert out.base_displacement > LIMIT and out.reward == -10.0 and out.done


@pytest.mark.parametrize("particle", [1, 3], ids=["tilt45", "revolute"])
def test_judge_small_wrong_axis_open_of_a_drawer_drags_base(drawer, particle):
    """Was a strict xfail: the 150 N / 2000 N/m point-grasp hand moved the base only 6-8 cm here (the spring
    lagged and the cabinet yawed about the grasp). The rigid stiff arm carries it: 0.18 m (45 degrees off),
    0.33 m (the revolute hypothesis)."""
    out = judge_execute(drawer, open_case(drawer, particle))
    assert out.base_displacement > LIMIT and out.reward == -10.0 and out.done


def test_kinematic_backend_agrees_with_judge_on_fixed_cases(drawer, door):
    pulls = [c for c in fixed_cases(drawer, [0, 1]) if c.label in ("PullH", "PullV", "Push")]
    opens = [(drawer, open_case(drawer, p, k)) for k in (0, 1) for p in range(4)]  # truth, 45 / 90 deg, revolute
    opens += [(door, open_case(door, p, k)) for k in (0, 1) for p in (0, 3)]  # truth, drawer-style
    for obj, case in opens + [(drawer, c) for c in pulls]:
        r = run_case(obj, case)
        (q_judge, base_judge), (q_kin, base_kin) = r.judge, r.kinematic
        assert (base_judge > LIMIT) == (base_kin > LIMIT), (obj.name, case.label, r.judge, r.kinematic)
        if base_judge <= LIMIT:  # the joint value only matters when the episode goes on
            tolerance = np.deg2rad(5.0) if obj.domain.model.joints[0][case.link].kind == REVOLUTE else 0.02
            assert abs(q_judge - q_kin) < tolerance, (obj.name, case.label, r.judge, r.kinematic)


def test_kinematic_backend_agrees_with_judge_on_true_axis_door_open(door):
    """Was a strict xfail: the world's holding drive (``SceneConfig.hold_force_limit = 5``, N m on a hinge)
    needed ~40 N at the face, more than this 5.6 kg cabinet's 27 N sliding friction, so the TRUE door stayed
    shut and the base slid 9 cm. ``JUDGE_SCENE`` holds at 0.5: the door opens to 1.26 of 1.27 rad."""
    r = run_case(door, open_case(door, 0, 0))
    assert abs(r.judge[0] - r.kinematic[0]) < np.deg2rad(5.0) and r.judge[1] < 0.01


def test_stiff_open_of_the_lightest_flap_does_not_chatter(door):
    """Regression: link 2 of doors seed 2 is a 0.12 kg flap (~1e-3 kg m^2 about its hinge). With the rigid
    grasp's full rotational gain about the hinge the explicit spring chattered and the flap stuck at 1.30 of
    1.51 rad; with the gain capped for the link's inertia (``gripper.HINGE_STIFFNESS_STEP``) it opens fully."""
    obj = door
    out = judge_execute(obj, open_case(obj, 0, 2))
    j = obj.joint_of_link[2]
    assert out.joint_positions[j] > obj.world.upper[j] - np.deg2rad(5.0) and out.base_displacement < 0.01


def test_a_pull_near_a_hinge_moves_nothing_in_the_judge_and_the_kinematic_backend(door):
    """Issue 7 (open_door): link 0 of doors seed 2 is a 0.17 kg flap held at 0.5 N m. 15 N pulled 2.1 cm from
    its hinge (face cell (0.9, 0.5): 0.31 N m) leaves it shut in the judge, where the kinematic backend used to
    predict a 1.18 rad swing; 20 cm from it (0.1, 0.5) both open it ~0.23 rad."""
    near = run_case(door, Case(("PullH:0", 0.9, 0.5), 0, "PullH"))
    far = run_case(door, Case(("PullH:0", 0.1, 0.5), 0, "PullH"))
    assert near.judge[0] < 0.01 and near.kinematic[0] < 0.01, (near.judge, near.kinematic)
    assert far.judge[0] > 0.15 and abs(far.judge[0] - far.kinematic[0]) < np.deg2rad(5.0), (far.judge, far.kinematic)


def test_holding_limit_is_the_worlds(tmp_path, generated):
    """``kinematics.holding_limit`` with a link's true mass and centre of mass is ``CabinetWorld``'s holding
    drive limit; doors seed 1 has a 2.6 kg flap held at 14 N m, more than 15 N can exert anywhere on it."""
    from perception.assets.kinematics import joint_axes

    world = CabinetWorld(load_partnet_mobility(generated(tmp_path, "doors", 1)),
                         dataclasses.replace(JUDGE_SCENE, render=False))
    config = ManipulationConfig()
    axes = joint_axes(world.desc, world.get_joint_positions(), world.base_pose())
    for j, jt in enumerate(world.desc.movable_joints):
        link = world.links[jt.child]
        origin, axis = axes[jt.name]
        kind = PRISMATIC if jt.type == "prismatic" else REVOLUTE
        centre = (link.entity_pose * link.cmass_local_pose).p
        ours = holding_limit(Joint(kind, np.asarray(axis), np.asarray(origin), 0.0, 1.0), link.mass, centre,
                             config.hold_force, config.hold_gravity_factor)
        assert ours == pytest.approx(world.hold_limits[j], rel=1e-5), jt.name
    assert world.hold_limits.max() > 10.0


def test_judge_world_holds_parts_at_rest(tmp_path, generated):
    """The judge's weak holding drives (0.5 N / N m, flaps at 1.5x their gravity load) still hold every part
    where it was set: 2 s at rest with random open joints moves nothing (measured <= 0.002 mm, joints <= 2e-4
    over shelf / drawers / doors / mixed seeds 0-3 and the real assets)."""
    scene = dataclasses.replace(JUDGE_SCENE, render=False)
    for family, seed in (("drawers", 2), ("doors", 1), ("doors", 2), ("mixed", 3)):
        world = CabinetWorld(load_partnet_mobility(generated(tmp_path, family, seed)), scene)
        q = world.sample_joint_positions(np.random.default_rng(seed), open_probability=1.0)
        world.set_joint_positions(q)
        base = world.base_pose()
        world.step(int(round(2.0 / world.config.timestep)))
        assert np.linalg.norm(world.base_pose()[:3, 3] - base[:3, 3]) < 1e-3, (family, seed)
        assert np.abs(world.get_joint_positions() - q).max() < 5e-3, (family, seed)


def test_physics_backend_agrees_with_judge_on_true_axis_and_sideways_opens(drawer):
    physics = PhysicsBackend(drawer.domain.model, drawer.domain.config)
    for case in (open_case(drawer, 0), open_case(drawer, 2)):
        r = run_case(drawer, case, physics)
        assert (r.judge[1] > LIMIT) == (r.physics[1] > LIMIT), (case.label, r.judge, r.physics)
    r = run_case(drawer, open_case(drawer, 0), physics)
    assert abs(r.judge[0] - r.physics[0]) < 0.02 and r.physics[1] < 0.01


def test_physics_backend_builds_and_returns_outcomes(cabinet_belief):
    """No renderer needed: the fixture cabinet's particles (truth, 30 degrees off, a door, 8 degrees off)."""
    domain = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(backend="physics"))
    physics = domain._physics
    q0 = domain.initial_state(0)[1]
    q, base = physics.outcome(0, q0, "OpenDrawer", 0, (domain.model.controller_param(PRISMATIC, 0, 0),))
    assert q == pytest.approx(0.3, abs=0.01) and base < 0.005  # the true axis opens fully, base unmoved
    q, base = physics.outcome(0, q0, "OpenDrawer", 0, (domain.model.controller_param(PRISMATIC, 0, 1),))
    assert base > LIMIT  # 30 degrees off: the base is dragged (0.13 m)
    step = domain.step(domain.initial_state(0), ("OpenDrawer:0", domain.model.controller_param(PRISMATIC, 0, 1)),
                       np.random.default_rng(0))
    assert step.reward == -10.0 and step.done and step.observation == ("dragged",)
    q, base = physics.outcome(0, q0, "PullH", 0, (0.5, 0.5))
    assert 0.04 < q <= 0.05 and base == pytest.approx(0.0, abs=1e-4)  # a 30 N pull moves the drawer, not the base
    assert physics.outcome(0, q0, "PullH", 0, (0.5, 0.5)) == (q, base)  # pack/unpack: replays bit-identically
    for i in range(domain.model.num_particles):
        step = domain.step(domain.initial_state(i), ("PullH:0", 0.5, 0.5), np.random.default_rng(0))
        assert step.next_state[3] < LIMIT and len(step.observation) == 25
    with pytest.raises(ValueError, match="backend"):
        ManipulationConfig(backend="mujoco")


def test_kinematic_backend_agrees_with_physics_on_the_fixture_opens(cabinet_belief):
    """No renderer needed: every Open hypothesis of the fixture cabinet's drawer (truth, 30 degrees off, a
    door, 8 degrees off) and the door's own / a drawer-style Open, executed on the truth particle."""
    belief = cabinet_belief()
    kinematic = ManipulationPOMDP(belief, ManipulationConfig())
    physics = ManipulationPOMDP(belief, ManipulationConfig(backend="physics"))
    q0 = kinematic.initial_state(0)[1]
    cases = [(0, i) for i in range(kinematic.model.num_particles)] + [(1, 0)]
    actions = []
    for link, i in cases:
        kind = kinematic.model.joints[i][link].kind
        actions.append(("OpenDrawer" if kind == PRISMATIC else "OpenDoor", link,
                        (kinematic.model.controller_param(kind, link, i),)))
    actions.append(("OpenDrawer", 1, (0.5,)))  # no particle calls the door a drawer: along its face normal
    for controller, link, params in actions:
        q_kin, base_kin = kinematic._outcome(0, q0, controller, link, params)
        q_phys, base_phys = physics._outcome(0, q0, controller, link, params)
        assert (base_kin > LIMIT) == (base_phys > LIMIT), (controller, link, params, base_kin, base_phys)
        if base_kin <= LIMIT:
            tolerance = np.deg2rad(5.0) if kinematic.model.joints[0][link].kind == REVOLUTE else 0.02
            assert abs(q_kin - q_phys) < tolerance, (controller, link, params, q_kin, q_phys)
