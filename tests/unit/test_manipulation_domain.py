"""The manipulation POMDP's kinematic backend on a hand-made cabinet belief (``cabinet_belief``, tests/conftest.py)."""
from __future__ import annotations

import numpy as np
import pytest

from perception.belief.particles import KinematicBelief
from planning.core.belief import ParticleBelief
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP
from robot.episode import initial_belief
from robot.kinematics import (PRISMATIC, REVOLUTE, Joint, compliant_pull,
                                                     deviation, follow, holding_limit)
from planning.solvers.registry import make_solver


@pytest.fixture
def domain(cabinet_belief) -> ManipulationPOMDP:
    return ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="open_drawer", target_link=0))


def open_action(domain: ManipulationPOMDP, hypothesis: int) -> tuple:
    kind = domain.model.joints[hypothesis][0].kind
    name = "OpenDrawer:0" if kind == PRISMATIC else "OpenDoor:0"
    return (name, domain.model.controller_param(kind, 0, hypothesis))


def run(domain, state, actions, rng):
    total = 0.0
    for a in actions:
        state, _, r, done = domain.step(state, a, rng)
        total += r
        if done:
            break
    return state, total


def test_known_model_plan_opens_picks_places(domain):
    rng = np.random.default_rng(0)
    state = domain.initial_state(0)
    plan = domain.heuristic_plan(state, 10)
    assert [a[0] for a in plan] == ["OpenDrawer:0", "Pick", "Place"]
    final, total = run(domain, state, plan, rng)
    assert total == 10.0 and final[4] and final[3] == 0.0
    assert final[1][0] == pytest.approx(0.3)


def test_wrong_axis_open_drags_base_and_fails(domain):
    rng = np.random.default_rng(0)
    s, _, r, done = domain.step(domain.initial_state(0), open_action(domain, 1), rng)  # 30 degrees off
    assert done and r == -10.0 and s[3] > 0.1
    s, _, r, done = domain.step(domain.initial_state(0), open_action(domain, 2), rng)  # a door hypothesis
    assert done and r == -10.0


def test_small_axis_error_still_opens(domain):
    s, _, r, done = domain.step(domain.initial_state(0), open_action(domain, 3), np.random.default_rng(0))
    assert not done and r == 0.0 and 0 < s[3] < 0.1 and s[1][0] > 0.25


def test_place_blocked_until_target_open(domain):
    rng = np.random.default_rng(0)
    s = domain.step(domain.initial_state(0), ("Pick",), rng).next_state
    s2, obs, r, done = domain.step(s, ("Place",), rng)
    assert obs == ("blocked",) and r == 0.0 and not done and s2 == s


def test_pull_reveals_joint_and_never_drags(domain):
    rng = np.random.default_rng(0)
    action = ("PullH:0", 0.5, 0.5)
    s, obs, _, _ = domain.step(domain.initial_state(0), action, rng)
    assert s[3] == 0.0 and 0.049 < s[1][0] < 0.05 - 0.5 / 2000  # the spring stretched by the hold and friction
    # every hypothesis' own outcome of the pull, scored against the observation the truth produced
    loglik = [domain.obs_log_likelihood(obs, domain.step(domain.initial_state(i), action, rng).next_state, action)
              for i in range(4)]
    assert int(np.argmax(loglik)) == 0
    assert loglik[2] < loglik[0] - 100  # the door hypothesis is ruled out by one pull
    # a pull into a revolute hypothesis that cannot follow still leaves the base where it was
    s, _, _, _ = domain.step(domain.initial_state(2), ("PullV:0", 0.5, 0.5), rng)
    assert s[3] == 0.0


def test_follow_and_deviation_are_exact():
    slide = Joint(PRISMATIC, np.array([-1.0, 0, 0]), np.zeros(3), 0.0, 0.3)
    assert follow(slide, 0.0, np.zeros(3), np.array([[-0.1, 0.05, 0.0]]))[0] == pytest.approx(0.1)
    gap, value = deviation(slide, 0.0, np.zeros(3), np.array([[-0.2, 0.0, 0.0], [-0.5, 0.0, 0.0]]))
    assert gap == pytest.approx(0.0) and value == pytest.approx(0.3)  # guarded: stops at the limit
    hinge = Joint(REVOLUTE, np.array([0, 0, 1.0]), np.zeros(3), 0.0, np.pi / 2)
    q = follow(hinge, 0.0, np.array([1.0, 0, 0]), np.array([[0.0, 2.0, 0.0]]))[0]
    assert q == pytest.approx(np.pi / 2)


def test_bad_config_and_target(cabinet_belief):
    with pytest.raises(ValueError, match="task"):
        ManipulationConfig(task="open_window")
    with pytest.raises(ValueError, match="target_link=5"):
        ManipulationPOMDP(cabinet_belief(), ManipulationConfig(target_link=5))


@pytest.mark.parametrize("solver", ["random", "pomcpow", "strug"])
def test_solvers_plan_on_the_domain(domain, solver):
    planner = make_solver(solver, domain, num_sims=60) if solver != "random" else make_solver(solver, domain)
    action, info = planner.plan(initial_belief(domain), np.random.default_rng(1))
    domain.action_schema.validate(action)


def test_belief_file_round_trip(tmp_path, cabinet_belief):
    belief = cabinet_belief({"object": "fixture"})
    loaded = KinematicBelief.load(belief.save(tmp_path / "belief.npz"))
    assert loaded.meta["object"] == "fixture" and np.array_equal(loaded.joint_type, belief.joint_type)
    with pytest.raises(FileNotFoundError, match="pipeline.belief"):
        KinematicBelief.load(tmp_path / "missing.npz")


def test_max_backup_prefers_finishing_over_free_pulls(domain):
    """After the drawer is open, Pick (then Place) beats a pull that changes nothing. With mean backups the
    deeply explored Pick branch averages below fresh, optimistically rolled-out pulls; max backups and the
    most visited root action fix that (the plan stage's search settings)."""
    rng = np.random.default_rng(0)
    opened = [domain.step(domain.initial_state(i), open_action(domain, 0), rng).next_state for i in (0, 3)]
    settings = dict(num_sims=300, max_depth=10, rollout="heuristic", hpw=True, backup="max", final_action="visits")
    for seed in range(3):
        planner = make_solver("pomcpow", domain, **settings)
        action, _ = planner.plan(ParticleBelief(opened), np.random.default_rng(seed))
        assert action[0] == "Pick"


def test_search_option_validation(cabinet_belief):
    with pytest.raises(ValueError, match="backup"):
        make_solver("pomcpow", ManipulationPOMDP(cabinet_belief()), backup="median")
    with pytest.raises(ValueError, match="final_action"):
        make_solver("strug", ManipulationPOMDP(cabinet_belief()), final_action="best")


def test_affordance_scores_bias_pull_grasps(cabinet_belief):
    belief = cabinet_belief()
    scores = np.zeros(len(belief.points))
    top_row = belief.segments[0] & (belief.points[:, 2] > 0.66)  # the drawer front's top strip only
    scores[top_row] = 1.0
    domain = ManipulationPOMDP(belief, ManipulationConfig(affordance_mix=1.0), grasp_scores=scores)
    rng = np.random.default_rng(0)
    for _ in range(50):
        action = domain.action_schema.sample_continuous(("PullH:0",), rng)
        assert domain.model.grasp_point(0, *action)[2] > 0.63  # drawn from the scored cells only
    with pytest.raises(ValueError, match="scores"):
        ManipulationPOMDP(belief, ManipulationConfig(), grasp_scores=np.ones(3))


def test_open_hypotheses_follow_the_current_belief(domain):
    rng = np.random.default_rng(0)
    belief = ParticleBelief([domain.initial_state(i) for i in range(4)], np.array([0.0, 0.0, 0.0, 1.0]))
    domain.set_belief_proposal(belief)
    for _ in range(20):
        (u,) = domain.action_schema.sample_continuous(("OpenDrawer:0",), rng)
        assert domain.model.controller_joint(0, 0, u)[0] == 3  # only particle 3 carries weight


def test_pull_near_a_hinge_cannot_beat_the_holding_drive(cabinet_belief):
    """Regression (issue 7, open_door): every 5 cm pull used to follow the joint to the point nearest its
    target, so a grasp 2-4 cm from a hinge promised a ~1 rad swing (a very informative pull) that the judge
    never showed: 15 N x 0.027 m = 0.41 N m cannot beat the 0.5 N m holding drive, so STRUG pulled there ten
    times. The fixture door hinges about its edge at y = 0.1; its first grasp cell is 2.5 cm from it."""
    domain = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="open_door", target_link=1))
    cells = [(0.01, 0.5), (0.99, 0.5)]
    y = [float(domain.model.grasp_point(1, *c)[1]) for c in cells]
    near, far = cells[int(np.argmin(y))], cells[int(np.argmax(y))]
    assert domain.config.pull_force * (min(y) - 0.1) < domain.config.hold_force
    rng = np.random.default_rng(0)
    assert domain.step(domain.initial_state(0), ("PullH:1",) + near, rng).next_state[1][1] == 0.0
    moved = domain.step(domain.initial_state(0), ("PullH:1",) + far, rng).next_state[1][1]
    assert 0.05 < moved < follow(domain.model.joints[0][1], 0.0, domain.model.grasp_point(1, *far),
                                 domain.model.grasp_point(1, *far)[None] + [-0.05, 0.0, 0.0])[0]


def test_a_heavy_flap_is_held_by_its_weight_where_a_side_door_of_its_size_opens():
    """A 0.6 x 0.7 m front (2.1 kg at 250 kg/m^3, 2 cm thick), pulled 15 N out at its free edge, 0.68 m from
    the hinge (10.2 N m): hinged at its top edge the world holds it with 1.5 x its gravity load (10.8 N m) and
    nothing moves; hinged at a vertical edge it is held at 0.5 N m and opens; a light top flap opens less far
    than the side door, its weight pulling it back."""
    mass, hold_base, factor = 250.0 * 0.6 * 0.7 * 0.02, 0.5, 1.5
    centre = np.array([0.01, 0.0, 0.65])  # behind the face x = 0, which faces -x
    top = Joint(REVOLUTE, np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), 0.0, 1.4)
    hold = holding_limit(top, mass, centre, hold_base, factor)
    assert hold == pytest.approx(1.5 * mass * 9.81 * 0.35, rel=1e-3)
    grasp = np.array([0.0, 0.0, 0.32])
    out = grasp + [-0.05, 0.0, 0.0]
    assert compliant_pull(top, 0.0, grasp, out, 2000.0, 15.0, hold, mass, centre) == 0.0
    assert follow(top, 0.0, grasp, out[None])[0] > 0.05  # what the old model predicted
    side = Joint(REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.0, -0.3, 0.65]), 0.0, 1.4)
    grasp_side = np.array([0.0, 0.28, 0.65])
    assert holding_limit(side, mass, centre, hold_base, factor) == hold_base
    q_side = compliant_pull(side, 0.0, grasp_side, grasp_side + [-0.05, 0.0, 0.0], 2000.0, 15.0, hold_base, mass,
                            centre)
    assert q_side > 0.05
    light = 0.3
    q_light = compliant_pull(top, 0.0, grasp, out, 2000.0, 15.0, holding_limit(top, light, centre, hold_base, factor),
                             light, centre)
    assert 0.0 < q_light < q_side


def test_config_mirrors_the_judged_world():
    """The kinematic model's holding drive and part density are the judge's world constants."""
    from perception.world.scene import SceneConfig
    from robot.judge import JUDGE_SCENE

    config = ManipulationConfig()
    assert config.hold_force == JUDGE_SCENE.hold_force_limit and config.part_density == JUDGE_SCENE.density
    assert SceneConfig().density == JUDGE_SCENE.density
