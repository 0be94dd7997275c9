"""LightDark2D: localize against the right wall, then stop in a vertical goal band (STRUG paper, Fig. 2).

Task sheet
----------
- State: ``(x, y, done)`` -- the agent's position in the box [0, 10]^2 (floats, arbitrary units) and a bool.
- Actions: ``(direction, length)`` with ``direction`` in {left, right, up, down} and ``length`` in [0, 1],
  or ``("stop",)``. A move displaces the agent by ``length`` along ``direction``, plus N(0, 0.05^2) noise on
  each axis, then clips to the box.
- Observations: after every action, at the next state: at the right wall (x >= 9.95) ``("x", x + e)``;
  at the top wall (y >= 9.95) ``("y", y + e)``; in the corner ``("xy", x + e1, y + e2)``; elsewhere
  ``"none"``; the e are independent N(0, 0.05^2).
- Reward: moves cost 0; stop gives +10 if 2.5 <= x <= 3.5 (any y), else -10.
- Termination: stop ends the episode (``done`` is True in the next state, position unchanged), or after
  ``max_steps`` (40) steps.
- Randomization: initial x ~ N(2, 1.5^2), y ~ N(5, 1.5^2), each clipped to [0, 10].
- Success: stopping inside the goal band. Only x matters: the right wall reveals the task-relevant
  coordinate, the top wall only the task-irrelevant one.
- Discount 0.95.
"""
from __future__ import annotations

import math

from planning.core.pomdp import DomainInfo, StepResult, validate_horizon
from planning.core.spaces import Action, ActionSchema, ContinuousParam, DiscreteChoice

LightDark2DState = tuple  # (x: float, y: float, done: bool)

BOX_LOW = 0.0
BOX_HIGH = 10.0
WALL = 9.95
GOAL_LOW = 2.5
GOAL_HIGH = 3.5
GOAL_CENTER = 3.0
CORRECT_REWARD = 10.0
INCORRECT_REWARD = -10.0
NO_OBSERVATION = "none"
STOP = ("stop",)

DIRECTIONS = {"left": (-1.0, 0.0), "right": (1.0, 0.0), "up": (0.0, 1.0), "down": (0.0, -1.0)}

# StepResult's generated __new__ costs ~100 ns a call; tuple.__new__ builds the same NamedTuple directly.
_new_tuple = tuple.__new__
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def _clip(v: float) -> float:
    return BOX_LOW if v < BOX_LOW else BOX_HIGH if v > BOX_HIGH else v


class LightDark2D:
    """The two-wall light-dark navigation task; see the module task sheet."""

    static_latent = False
    """The hidden position moves: every move adds N(0, 0.05^2) noise and clips at the box walls, so the
    belief changes through the dynamics (16 moves right put every particle at x = 10) as well as through
    observations."""

    def __init__(
        self,
        initial_mean: tuple[float, float] = (2.0, 5.0),
        initial_std: float = 1.5,
        motion_noise_std: float = 0.05,
        observation_noise_std: float = 0.05,
        discount: float = 0.95,
        max_steps: int = 40,
    ) -> None:
        validate_horizon("lightdark2d", discount, max_steps)
        if len(initial_mean) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in initial_mean):
            raise ValueError(f"lightdark2d: initial_mean must be two finite numbers (x, y), got {initial_mean!r}")
        for field, value, positive in (
            ("initial_std", initial_std, False),
            ("motion_noise_std", motion_noise_std, False),
            ("observation_noise_std", observation_noise_std, True),  # a log-density needs sigma > 0
        ):
            bad = not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0.0
            if bad or (positive and value == 0.0):
                bound = "> 0" if positive else ">= 0"
                raise ValueError(f"lightdark2d: {field} must be a finite number {bound}, got {value!r}")
        self.initial_mean = (float(initial_mean[0]), float(initial_mean[1]))
        self.initial_std = float(initial_std)
        self.motion_noise_std = float(motion_noise_std)
        self.observation_noise_std = float(observation_noise_std)
        self.info = DomainInfo(
            name="lightdark2d",
            discount=float(discount),
            max_steps=int(max_steps),
            reward_range=(INCORRECT_REWARD, CORRECT_REWARD),
            continuous_observations=True,
        )
        length = (ContinuousParam("length", 0.0, 1.0),)
        self.action_schema = ActionSchema(
            discrete=(DiscreteChoice("direction", ("left", "right", "up", "down", "stop")),),
            continuous={(d,): length for d in DIRECTIONS},
        )
        self._log_obs_norm = -math.log(self.observation_noise_std) - _HALF_LOG_2PI

    def sample_initial_state(self, rng) -> LightDark2DState:
        """x ~ N(2, 1.5^2), y ~ N(5, 1.5^2), each clipped to the box; not done."""
        x = _clip(rng.normal(self.initial_mean[0], self.initial_std))
        y = _clip(rng.normal(self.initial_mean[1], self.initial_std))
        return (x, y, False)

    def _observe(self, x: float, y: float, rng):
        sigma = self.observation_noise_std
        if x >= WALL:
            if y >= WALL:
                return ("xy", x + sigma * rng.standard_normal(), y + sigma * rng.standard_normal())
            return ("x", x + sigma * rng.standard_normal())
        if y >= WALL:
            return ("y", y + sigma * rng.standard_normal())
        return NO_OBSERVATION

    def step(self, state: LightDark2DState, action: Action, rng) -> StepResult:
        """Sample (s', o, r, done); stepping a done state returns it again with reward 0."""
        x, y, done = state
        if done:
            return _new_tuple(StepResult, (state, self._observe(x, y, rng), 0.0, True))
        name = action[0]
        if name == "stop":
            reward = CORRECT_REWARD if GOAL_LOW <= x <= GOAL_HIGH else INCORRECT_REWARD
            return _new_tuple(StepResult, ((x, y, True), self._observe(x, y, rng), reward, True))
        direction = DIRECTIONS.get(name)
        if direction is None or len(action) != 2:
            raise ValueError(f"lightdark2d: bad action {action!r}; expected ('stop',) or (direction, length)")
        length = action[1]
        noise = self.motion_noise_std
        x = _clip(x + direction[0] * length + noise * rng.standard_normal())
        y = _clip(y + direction[1] * length + noise * rng.standard_normal())
        return _new_tuple(StepResult, ((x, y, False), self._observe(x, y, rng), 0.0, False))

    def is_terminal(self, state: LightDark2DState) -> bool:
        """True once the agent has stopped."""
        return state[2]

    def obs_log_likelihood(self, obs, next_state: LightDark2DState, action: Action) -> float:
        """log Z(o | s', a): 0 for ``"none"`` away from the walls, Gaussian log-densities at them, else -inf."""
        x, y = next_state[0], next_state[1]
        at_x, at_y = x >= WALL, y >= WALL
        if not at_x and not at_y:
            return 0.0 if obs == NO_OBSERVATION else -math.inf
        if obs == NO_OBSERVATION:
            return -math.inf
        kind = obs[0]
        inv = 1.0 / self.observation_noise_std
        if at_x and at_y:
            if kind != "xy":
                return -math.inf
            zx, zy = (obs[1] - x) * inv, (obs[2] - y) * inv
            return -0.5 * (zx * zx + zy * zy) + 2.0 * self._log_obs_norm
        if kind != ("x" if at_x else "y"):
            return -math.inf
        z = (obs[1] - (x if at_x else y)) * inv
        return -0.5 * z * z + self._log_obs_norm

    def reinvigorate(self, action: Action, obs, n: int, rng) -> list[LightDark2DState]:
        """``n`` states consistent with ``obs``, drawn from an approximate posterior given ``obs`` alone.

        A wall reading fixes that coordinate near the reading (and at the wall); a coordinate the
        observation says nothing about is drawn uniformly over where ``obs`` allows it to be. The draws
        already follow the reading, so the particle filter keeps them equally weighted (weighting them by
        ``obs_log_likelihood`` again would count the observation twice).
        """
        done = action[0] == "stop"
        sigma = self.observation_noise_std
        kind = NO_OBSERVATION if obs == NO_OBSERVATION else obs[0]

        def near_wall(reading: float) -> float:
            return min(BOX_HIGH, max(WALL, reading + sigma * rng.standard_normal()))

        def off_wall() -> float:
            return WALL * rng.random()

        states = []
        for _ in range(n):
            if kind == "xy":
                x, y = near_wall(obs[1]), near_wall(obs[2])
            elif kind == "x":
                x, y = near_wall(obs[1]), off_wall()
            elif kind == "y":
                x, y = off_wall(), near_wall(obs[1])
            else:
                x, y = off_wall(), off_wall()
            states.append((x, y, done))
        return states

    def heuristic_plan(self, state: LightDark2DState, max_steps: int) -> list[Action]:
        """With (x, y) known and noise at its mean (0): stop now if x is in the goal band; else move
        left/right in unit steps (the last one shorter) to x = 3.0, the band centre, then stop.

        The centre, not the nearest band edge, because moves are really noisy and stop is not. If the
        band is out of reach within ``max_steps``, the plan only moves (return 0 beats -10).
        """
        x, _, done = state
        if done or max_steps < 1:
            return []
        if GOAL_LOW <= x <= GOAL_HIGH:
            return [STOP]
        distance = abs(x - GOAL_CENTER)
        direction = "left" if x > GOAL_CENTER else "right"
        full = int(math.floor(distance))
        moves: list[Action] = [(direction, 1.0)] * full
        remainder = distance - full
        if remainder > 1e-12:
            moves.append((direction, remainder))
        if len(moves) + 1 > max_steps:
            return moves[:max_steps]
        return moves + [STOP]
