"""Tiger (Kaelbling, Littman & Cassandra 1998), the terminating variant used in the STRUG paper.

Task sheet
----------
- State: ``int`` -- ``LEFT`` (0, tiger behind the left door), ``RIGHT`` (1), or ``TERMINAL`` (2) once a
  door has been opened.
- Actions: ``("listen",)``, ``("open_left",)``, ``("open_right",)`` (one discrete choice, no parameters).
- Observations: after ``listen``, ``"left"`` or ``"right"``: the tiger's true side with probability
  ``listen_accuracy`` (0.85), the other side otherwise; after opening a door, ``"none"``.
- Reward: ``listen_reward`` (-1) per listen; opening the tiger's door -10, the other door +10.
- Termination: the episode ends as soon as a door opens (the next state is ``TERMINAL``), or after
  ``max_steps`` (50) steps (a time limit, not a terminal state).
- Randomization: the tiger's side is uniform at the start and never moves.
- Success: opening the door without the tiger (+10).
- Discount 0.95.
"""
from __future__ import annotations

import math

from planning.core.pomdp import DomainInfo, StepResult, validate_horizon
from planning.core.spaces import Action, ActionSchema, DiscreteChoice

LEFT = 0
RIGHT = 1
TERMINAL = 2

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


class Tiger:
    """The terminating Tiger POMDP; see the module task sheet."""

    def __init__(
        self,
        listen_accuracy: float = 0.85,
        listen_reward: float = -1.0,
        discount: float = 0.95,
        max_steps: int = 50,
    ) -> None:
        validate_horizon("tiger", discount, max_steps)
        self.listen_accuracy = validate_probability("tiger", "listen_accuracy", listen_accuracy)
        self.listen_reward = validate_nonpositive("tiger", "listen_reward", listen_reward)
        self.info = DomainInfo(
            name="tiger",
            discount=float(discount),
            max_steps=int(max_steps),
            reward_range=(min(TIGER_REWARD, self.listen_reward), TREASURE_REWARD),
            continuous_observations=False,
        )
        self.action_schema = ActionSchema(discrete=(DiscreteChoice("action", ("listen", "open_left", "open_right")),))
        self._outcomes = self._outcome_table()
        self._log_correct = math.log(self.listen_accuracy)
        self._log_wrong = math.log(1.0 - self.listen_accuracy) if self.listen_accuracy < 1.0 else -math.inf

    def sample_initial_state(self, rng) -> int:
        """LEFT or RIGHT with probability 1/2 each."""
        return LEFT if rng.random() < 0.5 else RIGHT

    def _outcome_table(self) -> dict[str, dict[int, tuple[StepResult, StepResult]]]:
        """``table[action name][state] = (result if the listen is heard right, result otherwise)``.

        The model has only a handful of outcomes, so they are built once and ``step`` just picks one
        (the planners call it millions of times).
        """
        listen = {
            s: (
                StepResult(s, SIDE_NAMES[s], self.listen_reward, False),
                StepResult(s, SIDE_NAMES[1 - s], self.listen_reward, False),
            )
            for s in (LEFT, RIGHT)
        }
        table = {"listen": listen}
        for name, door in (("open_left", LEFT), ("open_right", RIGHT)):
            table[name] = {
                s: (StepResult(TERMINAL, NO_OBSERVATION, TIGER_REWARD if s == door else TREASURE_REWARD, True),) * 2
                for s in (LEFT, RIGHT)
            }
        done = (StepResult(TERMINAL, NO_OBSERVATION, 0.0, True),) * 2
        for outcomes in table.values():
            outcomes[TERMINAL] = done
        return table

    def step(self, state: int, action: Action, rng) -> StepResult:
        """Sample (s', o, r, done); stepping ``TERMINAL`` returns it again with reward 0."""
        outcomes = self._outcomes.get(action[0])
        if outcomes is None:
            raise ValueError(f"tiger: unknown action {action!r}; expected one of {self.action_schema.prefixes()}")
        try:
            heard, misheard = outcomes[state]
        except KeyError:
            raise ValueError(f"tiger: {state!r} is not a state (LEFT=0, RIGHT=1 or TERMINAL=2)") from None
        # Draw only when the outcome is random, so an open does not consume the stream.
        return heard if heard is misheard or rng.random() < self.listen_accuracy else misheard

    def is_terminal(self, state: int) -> bool:
        """True once a door has been opened."""
        return state == TERMINAL

    def obs_log_likelihood(self, obs: str, next_state: int, action: Action) -> float:
        """log Z(o | s', a); -inf for an observation ``step`` can never produce."""
        if action[0] == "listen":
            if next_state == TERMINAL or obs == NO_OBSERVATION:
                return -math.inf
            if obs == SIDE_NAMES[next_state]:
                return self._log_correct
            return self._log_wrong if obs == SIDE_NAMES[1 - next_state] else -math.inf
        return 0.0 if obs == NO_OBSERVATION else -math.inf

    def heuristic_plan(self, state: int, max_steps: int) -> list[Action]:
        """With the tiger's side known, open the other door at once (empty once terminal)."""
        if state == TERMINAL or max_steps < 1:
            return []
        return [OPEN_RIGHT if state == LEFT else OPEN_LEFT]
