"""Temporal abstraction through the action schema: a repeat count k as one more parameter of an action.

Inside the search an action node may hold a ``Macro(primitive, k)``: the primitive executed k times in
the generative model. Its reward is the discounted sum r_1 + g r_2 + ... + g^(k-1) r_k (stopping at a
terminal step), what follows it is discounted by g^k, and it keeps only the last observation, at the
last state. Observation model, and why it is sound: a macro is the open-loop policy "repeat a, ignore
the k-1 readings in between", which the real agent can execute too, so the value the tree assigns it
is achievable (it can only under-value information seen mid-macro, never invent any). The episode
still executes one primitive per decision (receding horizon): the search returns the primitive of the
best macro and plans again after it.

Why: with unit moves a tree 3 levels deep cannot reach a wall 8 moves away; k lets HPW widen how far a
controller runs the way it widens a step length.
"""
from __future__ import annotations

from typing import NamedTuple

from planning.core.pomdp import POMDP, StepResult
from planning.core.spaces import Action

_new_tuple = tuple.__new__


class Macro(NamedTuple):
    """``primitive`` executed ``repeat`` times (repeat >= 2; a single step is the plain primitive tuple)."""

    primitive: Action
    repeat: int


def primitive_of(action) -> Action:
    """The primitive the episode executes for a tree action (itself unless it is a ``Macro``)."""
    return action.primitive if type(action) is Macro else action


def repeat_ladder(max_repeat: int) -> tuple[int, ...]:
    """The repeat counts a new action draws from, uniformly: 1, 2, 4, ... up to ``max_repeat`` (included).

    Powers of two cover short and long runs with few distinct values, so a discrete controller with no
    continuous parameter holds only about log2(max_repeat) + 1 children.
    """
    if max_repeat < 1:
        raise ValueError(f"max_repeat must be >= 1, got {max_repeat}")
    ladder, k = [], 1
    while k < max_repeat:
        ladder.append(k)
        k *= 2
    ladder.append(max_repeat)
    return tuple(ladder)


class MacroModel:
    """``domain`` seen by the search: ``step`` also takes ``Macro`` actions; everything else forwards.

    Plain primitive actions go straight to the domain (so heuristic plans, rollouts and belief-reward
    code run unchanged); ``obs_log_likelihood`` of a macro is the primitive's at the last state.
    """

    def __init__(self, domain: POMDP) -> None:
        self.domain = domain
        self.info = domain.info
        self.action_schema = domain.action_schema
        self._gamma = domain.info.discount
        self._step = domain.step
        loglik = getattr(domain, "obs_log_likelihood", None)
        if callable(loglik):
            self._loglik = loglik
            self.obs_log_likelihood = self._macro_loglik

    def __getattr__(self, name: str):
        return getattr(self.domain, name)  # only reached for attributes not set in __init__

    def step(self, state, action, rng) -> StepResult:
        """One primitive step, or ``repeat`` of them with the discounted reward sum and the last observation."""
        if type(action) is not Macro:
            return self._step(state, action, rng)
        primitive, k = action
        step, gamma = self._step, self._gamma
        total, discount = 0.0, 1.0
        for _ in range(k):
            state, obs, reward, done = step(state, primitive, rng)
            total += discount * reward
            if done:
                break
            discount *= gamma
        return _new_tuple(StepResult, (state, obs, total, done))

    def _macro_loglik(self, obs, next_state, action) -> float:
        return self._loglik(obs, next_state, primitive_of(action))


def macro_model(domain: POMDP, max_repeat: int):
    """``MacroModel(domain)`` when macros are on (``max_repeat`` > 1), else ``domain`` itself."""
    return MacroModel(domain) if max_repeat > 1 else domain
