"""Tiny POMDPs the search tests share (imported as ``tests.unit.search_toys``)."""
from __future__ import annotations

from planning.core.pomdp import DomainInfo, StepResult
from planning.core.spaces import ActionSchema, DiscreteChoice


class Wages:
    """Reward 1 for every step worked, for ever, undiscounted: a value counts the steps a search looked ahead."""

    info = DomainInfo("wages", 1.0, 3, (0.0, 1.0), True)
    action_schema = ActionSchema((DiscreteChoice("a", ("work",)),))
    static_latent = True

    def sample_initial_state(self, rng):
        return 0

    def step(self, s, a, rng):
        return StepResult(s, 1e-3 * rng.standard_normal(), 1.0, False)

    def is_terminal(self, s):
        return False

    def obs_log_likelihood(self, obs, s, a):
        return -0.5 * (obs / 1e-3) ** 2

    def heuristic_plan(self, s, max_steps):
        return [("work",)] * max_steps


class Idle:
    """One action, reward 0, one observation, never ending."""

    info = DomainInfo("idle", 0.9, 5, (0.0, 1.0), False)
    action_schema = ActionSchema((DiscreteChoice("a", ("wait",)),))

    def sample_initial_state(self, rng):
        return 0

    def step(self, s, a, rng):
        return StepResult(s, "o", 0.0, False)

    def is_terminal(self, s):
        return False
