"""POMCPOW's observation weighting, HPW's widening limits, and POMCP/STRUG behaviour on tiger."""
from __future__ import annotations

import math

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.pomdp import DomainInfo, StepResult
from planning.core.spaces import ActionSchema, ContinuousParam, DiscreteChoice
from planning.domains import make_domain
from planning.domains.tiger import LEFT, RIGHT
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig
from planning.solvers.registry import make_solver
from planning.solvers.tree import ActionNode, BeliefNode
from tests.unit.search_toys import Wages


class TwoObservations:
    """One state s in {0, 1}; the observation is the state itself (+ tiny noise) and the episode ends at once."""

    info = DomainInfo("two", 0.9, 3, (0.0, 1.0), True)
    action_schema = ActionSchema((DiscreteChoice("a", ("go",)),))

    def sample_initial_state(self, rng):
        return 0

    def step(self, s, a, rng):
        return StepResult(s, float(s) + 1e-3 * rng.standard_normal(), float(s), True)

    def is_terminal(self, s):
        return False

    def obs_log_likelihood(self, obs, s, a):
        return -0.5 * ((obs - s) / 1e-3) ** 2


def test_a_reused_observation_node_weights_particles_by_its_own_observation():
    domain = TwoObservations()
    search = POMCPOW(domain, POMCPOWConfig(num_sims=1, k_obs=0.5, alpha_obs=0.0))
    node, anode = BeliefNode(), ActionNode(("go",))
    first = search._transition(node, anode, 0, np.random.default_rng(0))[0]  # creates the node of obs ~0
    anode.n = 5  # widening is now closed (1 child > 0.5 * 5^0)
    picked, *_ = search._transition(node, anode, 1, np.random.default_rng(1))  # a particle of state 1
    assert picked is first
    weights = np.diff([0.0, *first.cum_w])
    assert weights[0] > 0.5 and weights[1] < 1e-100  # state 1 does not explain the node's obs ~0


class Widening:
    info = DomainInfo("widening", 0.9, 5, (0.0, 1.0), True)
    action_schema = ActionSchema(
        (DiscreteChoice("mode", ("a", "b", "c")),),
        {("a",): (ContinuousParam("x", 0.0, 1.0),), ("b",): (ContinuousParam("x", 0.0, 1.0),)},
    )

    def sample_initial_state(self, rng):
        return 0.0

    def step(self, s, a, rng):
        reward = a[1] if len(a) > 1 else 0.2
        return StepResult(s, rng.normal(0.0, 1.0), reward, False)

    def is_terminal(self, s):
        return False

    def obs_log_likelihood(self, obs, s, a):
        return -0.5 * obs * obs


@pytest.mark.parametrize("k,alpha", [(1.0, 0.5), (2.0, 0.25)])
def test_hpw_never_holds_more_continuous_children_than_k_n_alpha(k, alpha):
    search = POMCPOW(Widening(), POMCPOWConfig(num_sims=400, hpw=True, k_action=k, alpha_action=alpha, max_depth=2))
    root = BeliefNode()
    from planning.core.random_source import FastRandom

    rng = FastRandom(np.random.default_rng(0))
    for _ in range(400):
        search._simulate(0.0, root, rng)
    for prefix in [("a",), ("b",), ("c",)]:
        n_prefix, _ = root.hpw[prefix]
        children = root.hpw[("continuous", prefix)]
        assert n_prefix > 0, "every discrete choice is tried"
        if prefix == ("c",):
            assert len(children) == 1  # no continuous parameters: one action
        else:
            # a child is added only while |children| <= k N^alpha, so at most floor(k N^alpha) + 1 exist
            assert len(children) <= math.floor(k * n_prefix**alpha) + 1


def test_strug_plan_info_carries_matrix_tru_bonus_and_timings():
    tiger = make_domain("tiger")
    belief = ParticleBelief([LEFT, RIGHT] * 50)
    action, info = make_solver("strug", tiger, num_sims=200, num_plan_particles=6).plan(belief, np.random.default_rng(0))
    assert action == ("listen",)
    assert info["S"].shape == (6, 6)
    assert info["root_tru"] > 0 and info["chosen_bonus"] > 0
    for key in ("seconds_per_particle_planning", "seconds_matrix", "seconds_search", "visits", "simulations"):
        assert key in info


def test_strug_opens_the_safe_door_when_certain():
    tiger = make_domain("tiger")
    belief = ParticleBelief([LEFT] * 100)
    action, info = make_solver("strug", tiger, num_sims=300).plan(belief, np.random.default_rng(0))
    assert action == ("open_right",) and info["root_tru"] == pytest.approx(0.0, abs=1e-9)


def test_strug_uses_eq7_on_a_domain_declaring_moving_latent_parameters():
    tiger = make_domain("tiger")
    tiger.static_latent = False
    assert make_solver("strug", tiger).node_tru
    assert not make_solver("strug", tiger, tru_estimator="root").node_tru  # eq. 8, as an explicit ablation
    assert not make_solver("strug", make_domain("tiger")).node_tru
    assert not make_solver("strug", make_domain("lightdark1d")).node_tru
    assert make_solver("strug", make_domain("lightdark2d")).node_tru  # its position moves (noise, clipping)


def test_saturated_observation_widening_does_not_count_picks_as_generations():
    """Regression (issue 20, item 6): M(hao) grows only while observation widening is open, as in
    Sunberg & Kochenderfer's POMCPOW; a pick from a saturated C(ha) is not a generation."""
    domain = TwoObservations()
    search = POMCPOW(domain, POMCPOWConfig(num_sims=1, k_obs=1.0, alpha_obs=0.0))
    node, anode = BeliefNode(), ActionNode(("go",))
    rng = np.random.default_rng(0)
    for state in (0, 1):  # widening open: |C(ha)| <= 1 * N^0, two generated children
        search._transition(node, anode, state, rng)
        anode.n += 1
    assert [o.m for o in anode.obs_list] == [1, 1] and anode.m_total == 2
    for i in range(50):  # saturated: every transition picks an existing child
        search._transition(node, anode, i % 2, rng)
        anode.n += 1
    assert [o.m for o in anode.obs_list] == [1, 1] and anode.m_total == 2
    assert sum(len(o.states) for o in anode.obs_list) == 52  # the particles were still appended


class Lottery:
    """State 0 or 1; the one action ends the episode with reward 1 - s and always observes "none"."""

    info = DomainInfo("lottery", 0.9, 3, (0.0, 1.0), False)
    action_schema = ActionSchema((DiscreteChoice("a", ("open",)),))

    def sample_initial_state(self, rng):
        return 0

    def step(self, s, a, rng):
        return StepResult(s, "none", 1.0 - s, True)

    def is_terminal(self, s):
        return False

    def obs_log_likelihood(self, obs, s, a):
        return 0.0


@pytest.mark.parametrize("path", ["_simulate", "_simulate_plain"])
def test_a_matched_observation_continues_with_its_own_draw_not_a_resample(path):
    """Regression: when G's observation matches an existing child exactly, (s', r) is itself an exact draw
    given (h, a, o), so Q averages independent rewards. Resampling B(hao) instead re-drew the first
    particle's reward (extended tiger: after 3 visits an Open could keep a first unlucky -10 at 0.85)."""
    from planning.core.random_source import FastRandom

    search = POMCPOW(Lottery(), POMCPOWConfig(num_sims=1, hpw=False))
    assert search.plain or path == "_simulate"
    root, rng = BeliefNode(), FastRandom(np.random.default_rng(0))
    simulate = getattr(search, path)
    simulate(1, root, rng)  # the first draw loses: reward 0, creates the "none" child
    for _ in range(30):
        simulate(0, root, rng)  # every later draw wins
    (anode,) = root.actions
    assert anode.n == 31 and anode.q == pytest.approx(30 / 31)


def test_a_terminal_step_keeps_its_own_reward_when_widening_is_saturated():
    """A pick from a saturated C(ha) resamples s' from the picked child (G's s' belongs to another reading),
    but a step that ends the episode has no continuation: its reward is G's own, so Q averages the rewards
    of independent draws instead of those of the picked child's particles."""
    search = POMCPOW(TwoObservations(), POMCPOWConfig(num_sims=1, k_obs=1.0, alpha_obs=0.0))
    node, anode = BeliefNode(), ActionNode(("go",))
    rng = np.random.default_rng(0)
    for state in (0, 1):  # two children, then widening is saturated
        search._transition(node, anode, state, rng)
        anode.n += 1
    rewards = []
    for _ in range(40):  # half of the picks land on child "0", whose particles earn 0
        rewards.append(search._transition(node, anode, 1, rng)[2])
        anode.n += 1
    assert rewards == [1.0] * 40


@pytest.mark.parametrize("solver", ["pomcp", "pomcpow"])
@pytest.mark.parametrize("rollout", ["random", "heuristic"])
def test_search_never_plans_past_the_steps_left_in_the_episode(solver, rollout):
    """Regression (issue 20, item 6): with 3 steps left, tree plus rollout see exactly 3 rewards, not max_depth."""
    planner = make_solver(solver, Wages(), num_sims=50, max_depth=50, rollout=rollout)
    _, info = planner.plan(ParticleBelief([0], steps_left=3), np.random.default_rng(0))
    assert info["depth_reached"] <= 3
    assert max(info["q_values"].values()) == pytest.approx(3.0)
    _, info = planner.plan(ParticleBelief([0]), np.random.default_rng(0))  # unknown: max_depth
    assert max(info["q_values"].values()) == pytest.approx(50.0)


def test_updater_and_episode_count_down_the_steps_left():
    from planning.core.simulate import run_episode
    from planning.core.updater import ParticleFilter, ParticleFilterConfig

    domain = make_domain("lightdark1d")
    seen = []

    class Record:
        def plan(self, belief, rng):
            seen.append(belief.steps_left)
            return (1,), {}

    belief = ParticleBelief([(2.0, False)] * 10)
    run_episode(domain, Record(), ParticleFilter(domain, ParticleFilterConfig(10)), belief,
                np.random.default_rng(0), np.random.default_rng(1), max_steps=4)
    assert seen == [4, 3, 2, 1]
    assert belief.steps_left is None  # the caller's belief is not mutated


@pytest.mark.parametrize("domain_name", ["tiger", "extended_tiger", "lightdark1d", "lightdark2d"])
@pytest.mark.parametrize("solver", ["pomcp", "pomcpow", "strug"])
def test_default_ucb_constant_is_the_maximum_reward_as_in_the_paper(domain_name, solver):
    """Issue 20, item 6: STRUG Sec. IV-C sets c to the maximum reward (10 here), not the range (20)."""
    domain = make_domain(domain_name)

    def constant(planner):
        return planner.search.c if solver == "strug" else planner.c

    assert constant(make_solver(solver, domain)) == domain.info.reward_range[1] == 10.0
    assert constant(make_solver(solver, domain, ucb_c=3.0)) == 3.0


def test_strug_plans_on_lightdark2d_with_node_tru():
    domain = make_domain("lightdark2d")
    rng = np.random.default_rng(0)
    belief = ParticleBelief.from_sampler(domain.sample_initial_state, 100, rng)
    action, info = make_solver("strug", domain, num_sims=60, rollout="belief_heuristic").plan(belief, rng)
    assert info["tru_estimator"] == "node" and info["simulations"] == 60 and info["root_tru"] > 0.0
