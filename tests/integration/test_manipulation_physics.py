"""The dynamics backends against the judge (SAPIEN on the TRUE object), issue 7 section 1.

Judge tests render (the judge's camera, the oracle belief's view) and skip without a SAPIEN render device;
the physics backend itself needs no renderer. Numbers quoted below were measured with the default
``ManipulationConfig`` (150 N Open hand, 2000 N/m spring) and ``SceneConfig``.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest_world import require_renderer  # noqa: E402
from manipulation_fixtures import cabinet_belief  # noqa: E402

from planning.domains.manipulation.backend_cases import Case, fixed_cases, judged_object, run_case  # noqa: E402
from planning.domains.manipulation.domain import ManipulationConfig, ManipulationPOMDP  # noqa: E402
from planning.domains.manipulation.kinematics import PRISMATIC  # noqa: E402
from planning.domains.manipulation.physics_backend import PhysicsBackend  # noqa: E402

LIMIT = ManipulationConfig().base_limit
TILTS = (45.0, 90.0)
"""Particles 1 and 2 of the test beliefs: the truth tilted by +45 and -90 degrees; particle 3 type-flipped."""


@pytest.fixture(scope="module")
def objects_root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("manipulation_objects")


@pytest.fixture(scope="module")
def drawer(objects_root):
    """drawers seed 2: two drawers of 0.29 m travel on an 8.6 kg cabinet."""
    require_renderer()
    return judged_object("drawers", 2, objects_root, tilts_deg=TILTS)


@pytest.fixture(scope="module")
def door(objects_root):
    """doors seed 2: four flap/side doors on a 5.6 kg cabinet."""
    require_renderer()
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


@pytest.mark.xfail(strict=True, reason="measured: with the default 150 N hand a 45-degree or revolute hypothesis on "
                   "this drawer (0.29 m travel) moves the base only 6-8 cm (2.5-10 cm over drawers seeds 0-3): the "
                   "spring lags by friction/stiffness and the base yaws more than it slides, so no -10")
@pytest.mark.parametrize("particle", [1, 3], ids=["tilt45", "revolute"])
def test_judge_small_wrong_axis_open_of_a_drawer_drags_base(drawer, particle):
    out = judge_execute(drawer, open_case(drawer, particle))
    assert out.base_displacement > LIMIT and out.reward == -10.0


def test_kinematic_backend_agrees_with_judge_on_fixed_cases(drawer, door):
    pulls = [c for c in fixed_cases(drawer, [0, 1]) if c.label in ("PullH", "PullV", "Push")]
    cases = [(drawer, open_case(drawer, 0, 0)), (drawer, open_case(drawer, 0, 1)), (drawer, open_case(drawer, 2)),
             (door, open_case(door, 3, 0)), (door, open_case(door, 3, 1))] + [(drawer, c) for c in pulls]
    for obj, case in cases:
        r = run_case(obj, case)
        (q_judge, base_judge), (q_kin, base_kin) = r.judge, r.kinematic
        assert (base_judge > LIMIT) == (base_kin > LIMIT), (obj.name, case.label, r.judge, r.kinematic)
        if base_judge <= LIMIT:  # the joint value only matters when the episode goes on
            assert abs(q_judge - q_kin) < 0.02, (obj.name, case.label, r.judge, r.kinematic)


@pytest.mark.xfail(strict=True, reason="measured: the world's holding drive (SceneConfig.hold_force_limit = 5, "
                   "N m on a hinge) needs ~40 N at the face centre, more than this 5.6 kg cabinet's 27 N sliding "
                   "friction, so the TRUE door does not open and the base slides 9 cm; with hold_force_limit=0.5 "
                   "the door opens to 1.24 rad with the base unmoved, as the kinematic backend predicts")
def test_kinematic_backend_agrees_with_judge_on_true_axis_door_open(door):
    r = run_case(door, open_case(door, 0, 0))
    assert abs(r.judge[0] - r.kinematic[0]) < np.deg2rad(5.0)


def test_physics_backend_agrees_with_judge_on_true_axis_and_sideways_opens(drawer):
    physics = PhysicsBackend(drawer.domain.model, drawer.domain.config)
    for case in (open_case(drawer, 0), open_case(drawer, 2)):
        r = run_case(drawer, case, physics)
        assert (r.judge[1] > LIMIT) == (r.physics[1] > LIMIT), (case.label, r.judge, r.physics)
    r = run_case(drawer, open_case(drawer, 0), physics)
    assert abs(r.judge[0] - r.physics[0]) < 0.02 and r.physics[1] < 0.01


def test_physics_backend_builds_and_returns_outcomes():
    """No renderer needed: the fixture cabinet's particles (truth, 30 degrees off, a door, 8 degrees off)."""
    domain = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(backend="physics"))
    physics = domain._physics
    q0 = domain.initial_state(0)[1]
    q, base = physics.outcome(0, q0, "OpenDrawer", 0, (domain.model.controller_param(PRISMATIC, 0, 0),))
    assert q == pytest.approx(0.3, abs=0.01) and base < 0.005  # the true axis opens fully, base unmoved
    q, base = physics.outcome(0, q0, "OpenDrawer", 0, (domain.model.controller_param(PRISMATIC, 0, 1),))
    assert base > 0.05  # 30 degrees off: the base is dragged
    q, base = physics.outcome(0, q0, "PullH", 0, (0.5, 0.5))
    assert 0.04 < q <= 0.05 and base == pytest.approx(0.0, abs=1e-4)  # a 30 N pull moves the drawer, not the base
    assert physics.outcome(0, q0, "PullH", 0, (0.5, 0.5)) == (q, base)  # pack/unpack: replays bit-identically
    for i in range(domain.model.num_particles):
        step = domain.step(domain.initial_state(i), ("PullH:0", 0.5, 0.5), np.random.default_rng(0))
        assert step.next_state[3] < LIMIT and len(step.observation) == 25
    with pytest.raises(ValueError, match="backend"):
        ManipulationConfig(backend="mujoco")
