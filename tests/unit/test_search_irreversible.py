"""Irreversible actions valued soundly (issue 20, item 7), on a toy cabinet built for it.

The cabinet is of the common kind with probability 0.9. ``open_common`` / ``open_rare`` (each with a
continuous "angle" that does not matter, so HPW spreads their visits over many children) end the episode:
+10 if the kind matches, else -10. ``probe`` costs 1 and shows the kind. Best: probe, then open the right
way (-1 + 0.95 * 10 = 8.5); ``open_common`` at once is worth 8; ``open_rare`` -8, yet a child of it seen
once, by a rollout from a rare particle, carries +10: an irreversible action that wins the root on one
lucky rollout unless the root's choice accounts for how little it was tried.
"""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.pomdp import DomainInfo, StepResult
from planning.core.spaces import ActionSchema, ContinuousParam, DiscreteChoice
from planning.solvers.registry import make_solver

COMMON, RARE = "common", "rare"


class RiskyCabinet:
    """State ``(kind, done)``; see the module docstring."""

    info = DomainInfo("risky_cabinet", 0.95, 10, (-10.0, 10.0), False)
    _angle = (ContinuousParam("angle", 0.0, 1.0),)
    action_schema = ActionSchema(
        (DiscreteChoice("a", ("probe", "open_common", "open_rare")),),
        {("open_common",): _angle, ("open_rare",): _angle},
    )
    static_latent = True

    def sample_initial_state(self, rng):
        return (RARE if rng.random() < 0.1 else COMMON, False)

    delayed = False
    """True: an open commits without reward; the next action, whatever it is, pays +-10 and ends (as a
    robot's Open commits to a hypothesis that the following pulls reveal)."""

    def step(self, s, a, rng):
        kind, done = s
        if done:
            return StepResult(s, "none", 0.0, True)
        if kind.startswith("opened"):
            return StepResult((kind, True), "none", 10.0 if kind.endswith("right") else -10.0, True)
        if a[0] == "probe":
            return StepResult(s, kind, -1.0, False)
        match = (a[0] == "open_rare") == (kind == RARE)
        if self.delayed:
            return StepResult(("opened_right" if match else "opened_wrong", False), "none", 0.0, False)
        return StepResult((kind, True), "none", 10.0 if match else -10.0, True)

    def is_terminal(self, s):
        return s[1]

    def obs_log_likelihood(self, obs, s, a):
        expected = s[0] if a[0] == "probe" and not s[1] and not s[0].startswith("opened") else "none"
        return 0.0 if obs == expected else -np.inf

    def heuristic_plan(self, s, max_steps):
        if s[0].startswith("opened"):
            return [("probe",)][:max_steps]
        return [("open_rare", 0.5) if s[0] == RARE else ("open_common", 0.5), ("probe",)][:max_steps]


def _belief(rng) -> ParticleBelief:
    return ParticleBelief.from_sampler(RiskyCabinet().sample_initial_state, 200, rng)


def _risky_picks(final_action: str, backup: str, seeds=range(20), solver="pomcpow", delayed=False) -> int:
    domain = RiskyCabinet()
    domain.delayed = delayed
    planner = make_solver(solver, domain, num_sims=300, hpw=True, rollout="heuristic", final_action=final_action,
                          backup=backup)
    belief = _belief(np.random.default_rng(10000))
    return sum(planner.plan(belief, np.random.default_rng(s))[0][0] == "open_rare" for s in seeds)


@pytest.mark.parametrize("delayed", [False, True])
def test_one_lucky_rollout_makes_the_highest_q_root_choice_open_the_wrong_way(delayed):
    """The failure the tests below guard against does happen here (so they mean something)."""
    assert _risky_picks("q", "mean", seeds=range(40), delayed=delayed) >= 3


@pytest.mark.parametrize("delayed", [False, True])
@pytest.mark.parametrize("backup", ["mean", "max", "robust"])
@pytest.mark.parametrize("final_action", ["lcb", "visits"])
def test_a_root_choice_that_counts_visits_never_opens_on_an_unsupported_hypothesis(final_action, backup, delayed):
    assert _risky_picks(final_action, backup, delayed=delayed) == 0


def test_lcb_still_commits_to_the_supported_irreversible_action_when_certain():
    domain = RiskyCabinet()
    planner = make_solver("pomcpow", domain, num_sims=300, hpw=True, rollout="heuristic", final_action="lcb")
    action, _ = planner.plan(ParticleBelief([(COMMON, False)] * 10), np.random.default_rng(0))
    assert action[0] == "open_common"
    action, _ = planner.plan(ParticleBelief([(RARE, False)] * 10), np.random.default_rng(0))
    assert action[0] == "open_rare"
