"""Temporal abstraction through the action schema (issue 20, item 2): repeat-k macro actions in the search."""
from __future__ import annotations

import math

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.pomdp import DomainInfo, StepResult
from planning.core.random_source import FastRandom
from planning.core.spaces import ActionSchema, ContinuousParam, DiscreteChoice
from planning.domains import make_domain
from planning.solvers.macro import Macro, MacroModel, repeat_ladder
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig
from planning.solvers.registry import make_solver
from planning.solvers.tree import BeliefNode
from tests.unit.search_toys import Wages


class Counter:
    """State t counts steps; reward t + 1 (so each step's reward differs); "end" stops the episode."""

    info = DomainInfo("counter", 0.9, 50, (0.0, 100.0), True)
    action_schema = ActionSchema(
        (DiscreteChoice("a", ("tick", "end", "slide")),), {("slide",): (ContinuousParam("x", 0.0, 1.0),)}
    )
    static_latent = True

    def sample_initial_state(self, rng):
        return 0

    def step(self, s, a, rng):
        done = a[0] == "end"
        return StepResult(s + 1, float(s + 1) + 1e-3 * rng.standard_normal(), float(s + 1), done)

    def is_terminal(self, s):
        return False

    def obs_log_likelihood(self, obs, s, a):
        return -0.5 * ((obs - s) / 1e-3) ** 2

    def heuristic_plan(self, s, max_steps):
        return [("tick",)] * max_steps


def test_a_macro_returns_the_discounted_sum_of_k_primitive_steps_and_the_last_observation():
    model, g = MacroModel(Counter()), 0.9
    sp, obs, reward, done = model.step(5, Macro(("tick",), 3), np.random.default_rng(0))
    assert sp == 8 and not done
    assert reward == pytest.approx(6 + g * 7 + g * g * 8)
    assert obs == pytest.approx(8.0, abs=0.01)  # the last step's reading only
    assert model.obs_log_likelihood(obs, sp, Macro(("tick",), 3)) == Counter().obs_log_likelihood(obs, sp, ("tick",))
    # a terminal step ends the macro: one reward, not three
    sp, _, reward, done = model.step(0, Macro(("end",), 3), np.random.default_rng(0))
    assert done and sp == 1 and reward == pytest.approx(1.0)
    # a plain primitive goes straight to the domain
    assert model.step(0, ("tick",), np.random.default_rng(0))[2] == 1.0


def test_the_repeat_ladder_is_powers_of_two_up_to_the_maximum():
    assert repeat_ladder(1) == (1,)
    assert repeat_ladder(8) == (1, 2, 4, 8)
    assert repeat_ladder(6) == (1, 2, 4, 6)
    with pytest.raises(ValueError):
        POMCPOWConfig(max_repeat=0)


@pytest.mark.parametrize("solver,hpw", [("pomcpow", False), ("pomcpow", True), ("pomcp", False)])
@pytest.mark.parametrize("rollout", ["random", "heuristic"])
def test_macros_count_their_steps_against_the_steps_left(solver, hpw, rollout):
    """A macro of k steps uses k of the horizon: with 3 steps left every value sees exactly 3 rewards."""
    extra = {"hpw": hpw} if solver == "pomcpow" else {}
    planner = make_solver(solver, Wages(), num_sims=200, max_depth=50, rollout=rollout, max_repeat=8,
                          repeat_actions="all", **extra)
    action, info = planner.plan(ParticleBelief([0], steps_left=3), np.random.default_rng(0))
    assert action == ("work",)  # the primitive of the best macro
    assert info["depth_reached"] <= 3
    assert all(v == pytest.approx(3.0) for v in info["q_values"].values())
    assert all("Macro" not in k or "repeat=2" in k or "repeat=3" in k for k in info["q_values"])  # k <= 3
    _, info = planner.plan(ParticleBelief([0]), np.random.default_rng(0))  # unknown horizon: max_depth
    assert max(info["q_values"].values()) == pytest.approx(50.0)


class Ticker(Counter):
    """Counter with "tick" as its only action: every path of the same length has the same return."""

    action_schema = ActionSchema((DiscreteChoice("a", ("tick",)),))


@pytest.mark.parametrize("solver", ["pomcpow", "pomcp"])
def test_a_macro_backup_discounts_what_follows_by_gamma_to_the_k(solver):
    """Tick for ever from t = 0 under gamma = 0.9: every root action's value is the same discounted sum."""
    domain = Ticker()
    extra = {"hpw": True} if solver == "pomcpow" else {}
    planner = make_solver(solver, domain, num_sims=300, max_depth=6, rollout="heuristic", max_repeat=4,
                          repeat_actions="all", **extra)
    _, info = planner.plan(ParticleBelief([0]), np.random.default_rng(0))
    exact = sum(0.9**t * (t + 1) for t in range(6))
    q = {k: v for k, v in info["q_values"].items() if "tick" in k}
    assert len(q) >= 2 and all(v == pytest.approx(exact, rel=1e-3) for v in q.values())


def test_hpw_widens_the_repeat_count_like_a_parameter():
    search = POMCPOW(Counter(), POMCPOWConfig(num_sims=1, hpw=True, k_action=2.0, alpha_action=0.5, max_depth=8,
                                              max_repeat=8, rollout="heuristic", repeat_actions="all"))
    root, rng = BeliefNode(), FastRandom(np.random.default_rng(0))
    for _ in range(400):
        search._simulate(0, root, rng)
    ticks = root.hpw[("continuous", ("tick",))]
    assert ticks[0].action == ("tick",)  # the first child is the primitive itself
    repeats = [a.repeat for a in ticks]
    assert len(repeats) == len(set(repeats)) and set(repeats) <= {1, 2, 4, 8} and len(repeats) >= 3
    n_prefix = root.hpw[("tick",)][0]
    assert len(ticks) <= math.floor(2.0 * n_prefix**0.5) + 1
    slides = root.hpw[("continuous", ("slide",))]
    assert len({a.repeat for a in slides}) >= 2  # continuous children draw k too


def test_by_default_only_parameterized_controllers_take_a_repeat_count():
    """``repeat_actions='continuous'``: k rides along with continuous parameters; a finite controller keeps one
    child (on finite schemas macros multiply the branching UCB must try in full)."""
    search = POMCPOW(Counter(), POMCPOWConfig(num_sims=1, hpw=True, max_depth=8, max_repeat=8, rollout="heuristic"))
    root, rng = BeliefNode(), FastRandom(np.random.default_rng(0))
    for _ in range(400):
        search._simulate(0, root, rng)
    assert [a.repeat for a in root.hpw[("continuous", ("tick",))]] == [1]
    assert len({a.repeat for a in root.hpw[("continuous", ("slide",))]}) >= 2
    pomcp = make_solver("pomcp", Counter(), max_repeat=8, action_values=2)
    assert {type(a) is Macro for a in pomcp.actions if a[0] == "tick"} == {False}
    assert sum(type(a) is Macro and a.primitive[0] == "slide" for a in pomcp.actions) == 2 * 3
    with pytest.raises(ValueError, match="repeat_actions"):
        POMCPOWConfig(repeat_actions="some")


def test_macros_off_by_default_leave_the_tree_one_primitive_per_action():
    search = POMCPOW(Counter(), POMCPOWConfig(num_sims=1, hpw=True, max_depth=8, rollout="heuristic"))
    root, rng = BeliefNode(), FastRandom(np.random.default_rng(0))
    for _ in range(200):
        search._simulate(0, root, rng)
    assert all(a.repeat == 1 and type(a.action) is not Macro for a in root.actions)
    assert len(root.hpw[("continuous", ("tick",))]) == 1


@pytest.mark.parametrize("solver", ["pomcpow", "strug", "entropy_regularized"])
def test_lightdark2d_tree_reaches_the_right_wall_with_macros(solver):
    """The right wall is 8 unit moves from b0's mean: primitive trees reach depth ~3, macro trees past 8."""
    domain = make_domain("lightdark2d")
    rng = np.random.default_rng(10000)
    belief = ParticleBelief.from_sampler(domain.sample_initial_state, 200, rng)
    belief.steps_left = 40
    planner = make_solver(solver, domain, num_sims=300, max_repeat=8, rollout="heuristic", hpw=True)
    action, info = planner.plan(belief, np.random.default_rng(0))
    domain.action_schema.validate(action)  # a primitive, not a macro
    assert info["depth_reached"] >= 9


def test_pomcp_random_rollouts_draw_primitives_when_macros_are_on():
    """Regression: POMCP's random rollout drew from its action list, macros included, and the domain's
    step rejected a Macro; the rollout draws primitives."""
    domain = make_domain("lightdark2d")
    rng = np.random.default_rng(10001)
    belief = ParticleBelief.from_sampler(domain.sample_initial_state, 100, rng)
    planner = make_solver("pomcp", domain, num_sims=100, max_repeat=8, rollout="random")
    action, _ = planner.plan(belief, np.random.default_rng(0))
    domain.action_schema.validate(action)
