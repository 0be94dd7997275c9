"""ExtendedTiger: Tiger where only every 4th consecutive listen is heard (STRUG paper, Sec. V).

Task sheet
----------
- State: ``(tiger_side, listen_counter, done)`` -- ``tiger_side`` 0 (left) or 1 (right), ``listen_counter``
  in 0 .. ``listens_per_observation`` - 1 (consecutive listens since the last heard one), ``done`` a bool.
  The counter is deterministic, so the agent always knows it; only the tiger's side is hidden.
- Actions: ``("listen",)``, ``("open_left",)``, ``("open_right",)``.
- Observations: a listen that brings the counter to ``listens_per_observation`` (4) yields ``"left"`` or
  ``"right"`` (the true side with probability ``listen_accuracy`` = 0.85) and resets the counter to 0;
  every other listen yields ``"none"``; opening a door yields ``"none"``.
- Reward: ``listen_reward`` (-0.5) per listen; opening the tiger's door -10, the other door +10.
- Termination: the episode ends as soon as a door opens (``done`` is True in the next state; the counter
  resets to 0 there), or after ``max_steps`` (50) steps.
- Randomization: the tiger's side is uniform at the start and never moves; the counter starts at 0.
- Success: opening the door without the tiger (+10).
- Discount 0.95.
"""
from __future__ import annotations

import math

from planning.core.pomdp import DomainInfo, StepResult, validate_horizon
from planning.core.spaces import Action, ActionSchema, DiscreteChoice
LEFT = 0
RIGHT = 1

LISTEN = ("listen",)
OPEN_LEFT = ("open_left",)
OPEN_RIGHT = ("open_right",)

NO_OBSERVATION = "none"
SIDE_NAMES = ("left", "right")

TIGER_REWARD = -10.0
TREASURE_REWARD = 10.0


def validate_probability(domain: str, field: str, value: float) -> float:
    """``value`` as a float if it is a probability in [0.5, 1], else a ValueError naming ``field``.

    Accuracies below 0.5 would make the observation names lie on average, which nobody means.
    """
    if not isinstance(value, (int, float)) or not 0.5 <= value <= 1.0:
        raise ValueError(f"{domain}: {field} must be a probability in [0.5, 1], got {value!r}")
    return float(value)


def validate_nonpositive(domain: str, field: str, value: float) -> float:
    """``value`` as a float if it is a finite cost (<= 0), else a ValueError naming ``field``."""
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value > 0.0:
        raise ValueError(f"{domain}: {field} must be a finite reward <= 0 (a cost), got {value!r}")
    return float(value)


ExtendedTigerState = tuple  # (tiger_side: int, listen_counter: int, done: bool)


class ExtendedTiger:
    """Tiger whose listens are heard only on every ``listens_per_observation``-th one in a row.

    ``Tiger`` is the one-listen case; it keeps its own ``int`` states through ``encode_state``.
    """

    NAME = "extended_tiger"
    STATE_SHAPE = "(tiger_side, listen_counter, done)"
    """How a state looks, for the error on a bad one."""

    def __init__(
        self,
        listen_accuracy: float = 0.85,
        listen_reward: float = -0.5,
        listens_per_observation: int = 4,
        discount: float = 0.95,
        max_steps: int = 50,
    ) -> None:
        name = self.NAME
        validate_horizon(name, discount, max_steps)
        self.listen_accuracy = validate_probability(name, "listen_accuracy", listen_accuracy)
        self.listen_reward = validate_nonpositive(name, "listen_reward", listen_reward)
        if (
            isinstance(listens_per_observation, bool)
            or not isinstance(listens_per_observation, int)
            or listens_per_observation < 1
        ):
            raise ValueError(f"{name}: listens_per_observation must be an integer >= 1, got {listens_per_observation!r}")
        self.listens_per_observation = listens_per_observation
        self.info = DomainInfo(
            name=name,
            discount=float(discount),
            max_steps=int(max_steps),
            reward_range=(min(TIGER_REWARD, self.listen_reward), TREASURE_REWARD),
            continuous_observations=False,
        )
        self.action_schema = ActionSchema(discrete=(DiscreteChoice("action", ("listen", "open_left", "open_right")),))
        self._outcomes = self._outcome_table()
        self._log_correct = math.log(self.listen_accuracy)
        self._log_wrong = math.log(1.0 - self.listen_accuracy) if self.listen_accuracy < 1.0 else -math.inf

    def encode_state(self, side: int, counter: int, done: bool) -> ExtendedTigerState:
        """The state with the tiger behind ``side``, ``counter`` listens since the last heard one."""
        return (side, counter, done)

    def tiger_side(self, state: ExtendedTigerState) -> int:
        """LEFT or RIGHT: the door the tiger is behind."""
        return state[0]

    def sample_initial_state(self, rng) -> ExtendedTigerState:
        """Tiger side uniform, counter 0, not done."""
        return self.encode_state(LEFT if rng.random() < 0.5 else RIGHT, 0, False)

    def _outcome_table(self) -> dict[str, dict[ExtendedTigerState, tuple[StepResult, StepResult]]]:
        """``table[action name][state] = (result if the listen is heard right, result otherwise)``.

        The state space is tiny (2 sides x ``listens_per_observation`` counters + done), so every outcome
        is built once and ``step`` just picks one (the planners call it millions of times).
        """
        state_of, last = self.encode_state, self.listens_per_observation - 1
        table: dict[str, dict] = {"listen": {}, "open_left": {}, "open_right": {}}
        for side in (LEFT, RIGHT):
            for counter in range(self.listens_per_observation):
                state = state_of(side, counter, False)
                if counter < last:
                    silent = StepResult(state_of(side, counter + 1, False), NO_OBSERVATION, self.listen_reward, False)
                    table["listen"][state] = (silent, silent)
                else:
                    table["listen"][state] = (
                        StepResult(state_of(side, 0, False), SIDE_NAMES[side], self.listen_reward, False),
                        StepResult(state_of(side, 0, False), SIDE_NAMES[1 - side], self.listen_reward, False),
                    )
                for name, door in (("open_left", LEFT), ("open_right", RIGHT)):
                    reward = TIGER_REWARD if side == door else TREASURE_REWARD
                    table[name][state] = (StepResult(state_of(side, 0, True), NO_OBSERVATION, reward, True),) * 2
            done = state_of(side, 0, True)
            for outcomes in table.values():
                outcomes[done] = (StepResult(done, NO_OBSERVATION, 0.0, True),) * 2
        return table

    def step(self, state: ExtendedTigerState, action: Action, rng) -> StepResult:
        """Sample (s', o, r, done); stepping a done state returns it again with reward 0."""
        outcomes = self._outcomes.get(action[0])
        if outcomes is None:
            raise ValueError(f"{self.NAME}: unknown action {action!r}; expected one of {self.action_schema.prefixes()}")
        try:
            heard, misheard = outcomes[state]
        except KeyError:
            raise ValueError(f"{self.NAME}: {state!r} is not a state {self.STATE_SHAPE}") from None
        # Draw only when the outcome is random, so silent listens and opens do not consume the stream.
        return heard if heard is misheard or rng.random() < self.listen_accuracy else misheard

    def is_terminal(self, state: ExtendedTigerState) -> bool:
        """True once a door has been opened."""
        return state[2]

    def obs_log_likelihood(self, obs: str, next_state: ExtendedTigerState, action: Action) -> float:
        """log Z(o | s', a); -inf for an observation ``step`` can never produce.

        A heard listen is recognisable from ``s'`` alone: it is a listen that left the counter at 0.
        """
        side, counter, done = next_state
        if action[0] != "listen" or done or counter != 0:
            return 0.0 if obs == NO_OBSERVATION else -math.inf
        if obs == SIDE_NAMES[side]:
            return self._log_correct
        return self._log_wrong if obs == SIDE_NAMES[1 - side] else -math.inf

    def heuristic_plan(self, state: ExtendedTigerState, max_steps: int) -> list[Action]:
        """With the tiger's side known, open the other door at once (empty once terminal)."""
        if self.is_terminal(state) or max_steps < 1:
            return []
        return [OPEN_RIGHT if self.tiger_side(state) == LEFT else OPEN_LEFT]
