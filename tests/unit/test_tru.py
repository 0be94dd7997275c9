"""Task-relevant uncertainty, the plan compatibility matrix and the STRUG / entropy bonuses."""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.belief_reward import RootParticles, sample_root_particles
from planning.core.pomdp import DomainInfo, StepResult
from planning.domains import make_domain
from planning.domains.tiger import LEFT, RIGHT
from planning.solvers.determinize import determinized_plan
from planning.solvers.entropy_bonus import EntropyBonus
from robot.domain import ManipulationPOMDP
from planning.solvers.tru import NodeTRUBonus, TRUBonus, compatibility_matrix, task_relevant_uncertainty


def tiger_matrix(states, rng):
    tiger = make_domain("tiger")
    plans = [determinized_plan(tiger, s, 10, rng) for s in states]
    return tiger, plans, compatibility_matrix(tiger, plans, states, rollouts=3, rng=rng)


def test_tru_is_zero_when_every_particle_shares_one_optimal_plan():
    rng = np.random.default_rng(0)
    states = (LEFT,) * 8
    _, plans, S = tiger_matrix(states, rng)
    assert all(p == plans[0] for p in plans)
    assert task_relevant_uncertainty(S, np.ones(8)) == 0.0


def test_tru_matches_hand_computation_on_uniform_tiger_belief():
    # Plans open the door without the tiger: +10 on particles of the same side, -10 on the others.
    # Every plan's mean under the uniform belief is 0, so eq. 6 gives sum_i sum_j (1/M) 10^2 = 100 M.
    rng = np.random.default_rng(0)
    states = (LEFT, RIGHT) * 3
    _, _, S = tiger_matrix(states, rng)
    expected_S = np.array([[10.0 if si == sj else -10.0 for sj in states] for si in states])
    np.testing.assert_allclose(S, expected_S)
    assert task_relevant_uncertainty(S, np.ones(6)) == pytest.approx(100.0 * 6)
    # weights need not be normalized
    assert task_relevant_uncertainty(S, np.full(6, 3.0)) == pytest.approx(600.0)


def test_tru_bonus_of_an_informative_listen_is_positive_and_opening_earns_none():
    rng = np.random.default_rng(1)
    states = (LEFT, RIGHT) * 5
    tiger, _, S = tiger_matrix(states, rng)
    root = RootParticles(states, np.zeros(len(states)))
    bonus = TRUBonus(tiger, beta=10.0, observation_samples=16, S=S, root=root)
    b = bonus.root_belief(None, rng)
    assert bonus.expected(b, ("listen",), rng) > 0.0
    assert bonus.expected(b, ("open_left",), rng) == 0.0
    heard_left = bonus.next_belief(b, ("listen",), "left", rng)
    assert bonus(LEFT, ("listen",), b, heard_left) > 0.0
    assert heard_left[0].weights[0] > heard_left[0].weights[1]


def test_a_move_that_observes_nothing_in_lightdark2d_earns_no_bonus():
    rng = np.random.default_rng(2)
    domain = make_domain("lightdark2d")
    belief = ParticleBelief.from_sampler(domain.sample_initial_state, 200, rng)
    root = sample_root_particles(belief, 12, rng)
    plans = [determinized_plan(domain, s, 40, rng) for s in root.states]
    S = compatibility_matrix(domain, plans, root.states, rollouts=2, rng=rng)
    assert task_relevant_uncertainty(S, root.weights) > 0.0
    bonus = TRUBonus(domain, beta=10.0, observation_samples=8, S=S, root=root)
    b = bonus.root_belief(belief, rng)
    # From x ~ N(2, 1.5^2) a short left move never reaches a wall: every particle observes "none".
    assert bonus.expected(b, ("left", 0.2), rng) == 0.0
    assert bonus(None, ("left", 0.2), b, bonus.next_belief(b, ("left", 0.2), "none", rng)) == 0.0


def test_entropy_bonus_is_positive_for_a_listen():
    rng = np.random.default_rng(3)
    tiger = make_domain("tiger")
    belief = ParticleBelief([LEFT, RIGHT] * 50)
    bonus = EntropyBonus(tiger, beta=10.0, observation_samples=8, num_particles=20, bin_width=0.5)
    b = bonus.root_belief(belief, rng)
    assert b[1] == pytest.approx(np.log(2))
    assert bonus.expected(b, ("listen",), rng) > 0.0


def test_compatibility_matrix_rejects_zero_rollouts():
    with pytest.raises(ValueError, match="rollouts"):
        compatibility_matrix(make_domain("tiger"), [[("listen",)]], (LEFT,), rollouts=0, rng=np.random.default_rng())


def test_generic_determinized_planner_finds_the_treasure_without_a_heuristic():
    tiger = make_domain("tiger")
    plan = determinized_plan(tiger, LEFT, 10, np.random.default_rng(0), use_heuristic=False)
    assert plan[-1] == ("open_right",)
    domain = make_domain("lightdark1d")
    plan = determinized_plan(domain, (2.4, False), 20, np.random.default_rng(0), use_heuristic=False)
    state, total = (2.4, False), 0.0
    for a in plan:
        state, _, r, done = domain.step(state, a, np.random.default_rng(0))
        total += r
    assert total == 10.0


def _carried(states):
    return RootParticles(tuple(states), np.zeros(len(states)))


def _node_bonus(domain, root, rng, beta=0.25):
    return NodeTRUBonus(domain, beta=beta, root=root, plan_indices=tuple(int(i) for i in rng.permutation(20)[:4]),
                        horizon=40, rng=rng, unbiased=True)


def test_eq7_sees_a_collapse_through_the_dynamics_that_eq8_misses():
    """Regression (issue 20, item 3): clipping at lightdark2d's left wall localizes x with no observation
    ("none" everywhere): eq. 8's reweighting sees nothing, TRU on the node's own particles drops to 0."""
    rng = np.random.default_rng(0)
    domain = make_domain("lightdark2d")
    root = _carried([(x, 5.0, False) for x in np.linspace(0.1, 0.9, 20)])
    plans = [domain.heuristic_plan(s, 40) for s in root.states]
    eq8 = TRUBonus(domain, beta=1 / 20, S=compatibility_matrix(domain, plans, root.states, 5, rng), root=root)
    assert eq8.expected(eq8.root_belief(None, rng), ("left", 1.0), rng) == 0.0
    eq7 = _node_bonus(domain, root, rng)
    b = eq7.root_belief(None, rng)
    assert b[1] > 0.0
    assert eq7.expected(b, ("left", 1.0), rng) == pytest.approx(b[1] * 0.25)  # all of it: TRU(b') = 0


def test_eq7_pays_little_for_a_split_that_carries_no_task_information():
    """Issue 20, item 3: top-wall readings split the particles by y only; with the effective-particle
    correction the bonus is small next to that of a task-relevant collapse (eq. 8 paid 6.6 vs 0 here)."""
    rng = np.random.default_rng(1)
    domain = make_domain("lightdark2d")
    at_top = _carried([(x, 9.97 + 0.0015 * i, False) for i, x in enumerate(np.linspace(1.0, 3.0, 20))])
    at_left = _carried([(x, 5.0, False) for x in np.linspace(0.1, 0.9, 20)])

    def mean_bonus(root, action):
        values = []
        for _ in range(10):
            bonus = _node_bonus(domain, root, rng)
            values.append(bonus.expected(bonus.root_belief(None, rng), action, rng))
        return float(np.mean(values))

    irrelevant, relevant = mean_bonus(at_top, ("up", 0.0)), mean_bonus(at_left, ("left", 1.0))
    assert relevant > 10.0 and abs(irrelevant) < 0.15 * relevant


def test_common_noise_makes_eq7_tru_a_function_of_the_belief_alone():
    """Issue 20, bonus farming: with ``noise_seed`` every TRU evaluation executes plans with the same noise,
    so TRU(b) - TRU(b') holds no independent execution noise for the search's max to farm; without it,
    two evaluations of one belief differ."""
    domain = make_domain("lightdark2d")
    rng = np.random.default_rng(3)
    root = _carried([(x, 5.0, False) for x in rng.uniform(1.0, 6.0, 20)])
    plans = tuple(int(i) for i in rng.permutation(20)[:4])
    common = NodeTRUBonus(domain, beta=0.25, root=root, plan_indices=plans, horizon=40, rng=rng, noise_seed=7)
    fresh = NodeTRUBonus(domain, beta=0.25, root=root, plan_indices=plans, horizon=40, rng=rng)
    assert common.uncertainty(root) == common.uncertainty(root)
    assert len({fresh.uncertainty(root) for _ in range(5)}) > 1


class _Commit:
    """Two kinds, 50/50. ``probe`` shows the kind at a cost; ``commit_a`` / ``commit_b`` bet on it and show it
    too (an Open whose outcome reveals the hypothesis). ``irreversible`` is set per test."""

    info = DomainInfo("commit", 0.95, 5, (-10.0, 10.0), False)
    irreversible = None

    def step(self, s, a, rng):
        return StepResult(s, s, -1.0 if a[0] == "probe" else 0.0, False)

    def is_terminal(self, s):
        return False

    def obs_log_likelihood(self, obs, s, a):
        return 0.0 if obs == s else -np.inf


@pytest.mark.parametrize("declared", [False, True])
def test_an_irreversible_action_earns_no_tru_bonus_for_what_it_reveals(declared):
    """Issue 20, item 7: the robot's Open on a hypothesis the belief barely supports was also paid the TRU
    its success would remove, and won the root before any pull (docs/results.md, issue 20). With
    ``irreversible`` declared the bet earns nothing; probing, which reveals the same, still earns it."""
    domain = _Commit()
    if declared:
        domain.irreversible = lambda a: a[0].startswith("commit")
    root = RootParticles(("a", "b"), np.zeros(2))
    bonus = TRUBonus(domain, beta=1.0, S=np.array([[10.0, -10.0], [-10.0, 10.0]]), root=root)
    b = bonus.root_belief(None, np.random.default_rng(0))
    rng = np.random.default_rng(0)
    assert bonus.expected(b, ("probe",), rng) == pytest.approx(200.0)
    assert bonus.expected(b, ("commit_a",), rng) == (0.0 if declared else pytest.approx(200.0))
    after = bonus.next_belief(b, ("commit_a",), "a", rng)
    assert bonus(None, ("commit_a",), b, after) == (0.0 if declared else pytest.approx(200.0))


def test_the_robot_domain_declares_its_opens_irreversible():
    irreversible = ManipulationPOMDP.irreversible
    assert irreversible(None, ("OpenDrawer:2", 0.4)) and irreversible(None, ("OpenDoor:0", 0.1))
    assert not any(irreversible(None, a) for a in [("PullH:0", 0.2, 0.3), ("Push:1", 0.5, 0.5), ("Pick",), ("Place",)])
