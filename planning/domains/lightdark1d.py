"""LightDark1D, as POMDPModels.jl's ``LightDark1D`` (Platt et al. 2010; Sunberg & Kochenderfer 2018).

Task sheet
----------
- State: ``(y, done)`` -- ``y`` the agent's position on the real line (a float, unbounded), ``done`` a bool.
- Actions: ``(move,)`` with ``move`` in (-1, 0, +1): -1 and +1 move the agent exactly one unit; 0 stops.
- Observations: after every action, ``y' + N(0, s(y')^2)`` at the next state's position, with
  ``s(y) = |y - 5| / sqrt(2) + 0.01``: nearly exact near the light at y = 5, noisy far from it.
- Reward: moves cost 0; stop gives +10 if |y| < 1, else -10.
- Termination: stop ends the episode (``done`` is True in the next state, y unchanged), or after
  ``max_steps`` (100) steps.
- Randomization: initial y ~ N(2, 3^2).
- Success: stopping with |y| < 1. The agent must first walk towards the light to localize itself.
- Discount 0.9.
"""
from __future__ import annotations

import math

from planning.core.pomdp import DomainInfo, StepResult, validate_horizon
from planning.core.random_source import FastRandom
from planning.core.spaces import Action, ActionSchema, DiscreteChoice

LightDark1DState = tuple  # (y: float, done: bool)

LIGHT_POSITION = 5.0
GOAL_RADIUS = 1.0
CORRECT_REWARD = 10.0
INCORRECT_REWARD = -10.0
STOP = (0,)

_INV_SQRT2 = 1.0 / math.sqrt(2.0)
# StepResult's generated __new__ costs ~100 ns a call; tuple.__new__ builds the same NamedTuple directly.
_new_tuple = tuple.__new__
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def observation_std(y: float) -> float:
    """s(y) = |y - 5| / sqrt(2) + 0.01, the observation noise standard deviation at position ``y``."""
    return abs(y - LIGHT_POSITION) * _INV_SQRT2 + 0.01


class LightDark1D:
    """POMDPModels.jl's LightDark1D; see the module task sheet."""

    def __init__(
        self,
        initial_mean: float = 2.0,
        initial_std: float = 3.0,
        discount: float = 0.9,
        max_steps: int = 100,
    ) -> None:
        validate_horizon("lightdark1d", discount, max_steps)
        if not isinstance(initial_mean, (int, float)) or not math.isfinite(initial_mean):
            raise ValueError(f"lightdark1d: initial_mean must be a finite number, got {initial_mean!r}")
        if not isinstance(initial_std, (int, float)) or not math.isfinite(initial_std) or initial_std < 0.0:
            raise ValueError(f"lightdark1d: initial_std must be a finite number >= 0, got {initial_std!r}")
        self.initial_mean = float(initial_mean)
        self.initial_std = float(initial_std)
        self.info = DomainInfo(
            name="lightdark1d",
            discount=float(discount),
            max_steps=int(max_steps),
            reward_range=(INCORRECT_REWARD, CORRECT_REWARD),
            continuous_observations=True,
        )
        self.action_schema = ActionSchema(discrete=(DiscreteChoice("move", (-1, 0, 1)),))

    def sample_initial_state(self, rng) -> LightDark1DState:
        """y ~ N(initial_mean, initial_std^2), not done."""
        return (self.initial_mean + self.initial_std * rng.standard_normal(), False)

    def step(self, state: LightDark1DState, action: Action, rng) -> StepResult:
        """Sample (s', o, r, done); stepping a done state returns it again with reward 0."""
        y, done = state
        move = action[0]
        if done:
            reward = 0.0
        elif move == 0:
            done = True
            reward = CORRECT_REWARD if abs(y) < GOAL_RADIUS else INCORRECT_REWARD
        elif move == 1 or move == -1:
            y = y + move
            reward = 0.0
        else:
            raise ValueError(f"lightdark1d: unknown action {action!r}; expected (-1,), (0,) or (1,)")
        obs = y + (abs(y - LIGHT_POSITION) * _INV_SQRT2 + 0.01) * rng.standard_normal()
        return _new_tuple(StepResult, ((y, done), obs, reward, done))

    def is_terminal(self, state: LightDark1DState) -> bool:
        """True once the agent has stopped."""
        return state[1]

    def obs_log_likelihood(self, obs: float, next_state: LightDark1DState, action: Action) -> float:
        """log N(obs; y', s(y')^2)."""
        y = next_state[0]
        sigma = abs(y - LIGHT_POSITION) * _INV_SQRT2 + 0.01
        z = (obs - y) / sigma
        return -0.5 * z * z - math.log(sigma) - _HALF_LOG_2PI

    def reinvigorate(self, action: Action, obs: float, n: int, rng) -> list[LightDark1DState]:
        """``n`` states plausible under ``obs``: y ~ N(obs, s(obs)^2), done as ``action`` leaves it.

        Draws from an approximate posterior given ``obs`` alone (the prior has just failed to explain it),
        so the particle filter keeps them equally weighted: weighting them by ``obs_log_likelihood`` again
        would count the observation twice. s(obs) approximates s(y) because the noise is small where it
        matters.
        """
        done = action[0] == 0
        sigma = observation_std(obs)
        return [(obs + sigma * rng.standard_normal(), done) for _ in range(n)]

    def heuristic_plan(self, state: LightDark1DState, max_steps: int) -> list[Action]:
        """With y known, round(|y|) unit moves toward 0 (ending in [-0.5, 0.5], the goal's middle), then stop.

        The middle rather than the first point inside (floor), so the plan still succeeds on a state up
        to 0.5 away: plans of nearby particles are compatible, which is what TRU measures.

        If the goal is out of reach within ``max_steps``, stopping could only earn -10, so the plan moves
        toward 0 for all ``max_steps`` steps instead (return 0).
        """
        y, done = state
        if done or max_steps < 1:
            return []
        moves = int(math.floor(abs(y) + 0.5))  # round half up: |y| - moves lies in [-0.5, 0.5)
        toward = (-1,) if y > 0 else (1,)
        if moves + 1 > max_steps:
            return [toward] * max_steps
        return [toward] * moves + [STOP]

    def heuristic_return(self, state: LightDark1DState, max_steps: int, rng: FastRandom) -> float:
        """The discounted return of ``heuristic_plan(state, max_steps)`` executed by ``step`` (what
        ``planning.solvers.common.execute_plan`` computes), without the steps: the path is deterministic,
        so only the reward of the final stop counts; ``rng`` skips the normals the steps' observations
        would have drawn (one per step), leaving it where ``execute_plan`` would."""
        y, done = state
        if done or max_steps < 1:
            return 0.0
        moves = int(math.floor(abs(y) + 0.5))
        move = -1 if y > 0 else 1
        if moves + 1 > max_steps:  # moves only: every reward is 0
            rng.skip_normals(max_steps)
            return 0.0
        gamma, discount = self.info.discount, 1.0
        for _ in range(moves):
            y = y + move
            discount *= gamma
        rng.skip_normals(moves + 1)
        return 0.0 + discount * (CORRECT_REWARD if abs(y) < GOAL_RADIUS else INCORRECT_REWARD)
