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

from planning.core.spaces import Action
from planning.domains.extended_tiger import (
    LEFT,
    LISTEN,
    NO_OBSERVATION,
    OPEN_LEFT,
    OPEN_RIGHT,
    RIGHT,
    SIDE_NAMES,
    TIGER_REWARD,
    TREASURE_REWARD,
    ExtendedTiger,
)

TERMINAL = 2

__all__ = ["LEFT", "LISTEN", "NO_OBSERVATION", "OPEN_LEFT", "OPEN_RIGHT", "RIGHT", "SIDE_NAMES", "TERMINAL",
           "TIGER_REWARD", "TREASURE_REWARD", "Tiger"]


class Tiger(ExtendedTiger):
    """The terminating Tiger POMDP (see the module task sheet): ExtendedTiger with every listen heard,
    whose states are the plain ints ``LEFT``, ``RIGHT`` and ``TERMINAL``."""

    NAME = "tiger"
    STATE_SHAPE = "(LEFT=0, RIGHT=1 or TERMINAL=2)"

    def __init__(
        self,
        listen_accuracy: float = 0.85,
        listen_reward: float = -1.0,
        discount: float = 0.95,
        max_steps: int = 50,
    ) -> None:
        super().__init__(listen_accuracy, listen_reward, 1, discount, max_steps)

    def encode_state(self, side: int, counter: int, done: bool) -> int:
        """``TERMINAL`` once done, else the tiger's side (the counter is always 0)."""
        return TERMINAL if done else side

    def tiger_side(self, state: int) -> int:
        return state

    def is_terminal(self, state: int) -> bool:
        """True once a door has been opened."""
        return state == TERMINAL

    def obs_log_likelihood(self, obs: str, next_state: int, action: Action) -> float:
        """log Z(o | s', a); -inf for an observation ``step`` can never produce, and for any after a listen
        into ``TERMINAL`` (only stepping a finished episode makes one)."""
        if action[0] == "listen":
            if next_state == TERMINAL or obs == NO_OBSERVATION:
                return -math.inf
            if obs == SIDE_NAMES[next_state]:
                return self._log_correct
            return self._log_wrong if obs == SIDE_NAMES[1 - next_state] else -math.inf
        return 0.0 if obs == NO_OBSERVATION else -math.inf
