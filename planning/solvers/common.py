"""Pieces every tree search shares: budgets, UCB constants, rollouts."""
from __future__ import annotations

import time
from dataclasses import dataclass

from planning.core.pomdp import POMDP
from planning.core.random_source import FastRandom


@dataclass(frozen=True)
class SearchBudget:
    """Stop when either limit is reached; at least one must be set."""

    num_sims: int | None
    max_seconds: float | None

    def __post_init__(self) -> None:
        if self.num_sims is None and self.max_seconds is None:
            raise ValueError("solver budget: set num_sims and/or max_seconds")
        if self.num_sims is not None and self.num_sims < 1:
            raise ValueError(f"solver.num_sims must be >= 1, got {self.num_sims}")
        if self.max_seconds is not None and not self.max_seconds > 0:
            raise ValueError(f"solver.max_seconds must be > 0, got {self.max_seconds}")

    def iterations(self):
        """Yield simulation indices until the budget is spent (time checked every 16 simulations)."""
        limit = self.num_sims if self.num_sims is not None else 1 << 62
        deadline = None if self.max_seconds is None else time.perf_counter() + self.max_seconds
        i = 0
        while i < limit:
            if deadline is not None and (i & 15) == 0 and time.perf_counter() > deadline:
                return
            yield i
            i += 1


def validate_common(name: str, max_depth: int, ucb_c: float | None) -> None:
    """Fail before any work on a bad search setting, naming the field."""
    if max_depth < 1:
        raise ValueError(f"{name}.max_depth must be >= 1, got {max_depth}")
    if ucb_c is not None and ucb_c < 0:
        raise ValueError(f"{name}.ucb_c must be >= 0, got {ucb_c}")


def default_ucb_c(domain: POMDP, ucb_c: float | None) -> float:
    """The UCB exploration constant (eq. 10's c): the configured one, else the domain's maximum one-step
    reward, as the STRUG paper sets it ("we set c to be the maximum reward", Sec. IV-C). A domain whose
    rewards are all <= 0 has no positive maximum to explore with; it gets the reward range instead."""
    if ucb_c is not None:
        return ucb_c
    lo, hi = domain.info.reward_range
    return float(hi) if hi > 0 else float(hi - lo)


def execute_plan(domain: POMDP, plan, state, rng) -> float:
    """Discounted return of the open-loop ``plan`` from ``state`` (stops at a terminal transition)."""
    gamma, step = domain.info.discount, domain.step
    total, discount = 0.0, 1.0
    for action in plan:
        state, _, reward, done = step(state, action, rng)
        total += discount * reward
        if done:
            break
        discount *= gamma
    return total


def random_rollout(domain: POMDP, state, depth: int, rng, pick_action) -> float:
    """Discounted return of ``depth`` steps of ``pick_action(rng)`` actions (stops at a terminal transition)."""
    gamma, step = domain.info.discount, domain.step
    total, discount = 0.0, 1.0
    for _ in range(depth):
        state, _, reward, done = step(state, pick_action(rng), rng)
        total += discount * reward
        if done:
            break
        discount *= gamma
    return total


def heuristic_rollout(domain: POMDP, state, depth: int, rng) -> float:
    """Discounted return of the domain's ``heuristic_plan`` from ``state`` (the plan it would follow if
    ``state`` were known), executed open loop for at most ``depth`` steps.

    It estimates the value of knowing the state: optimistic under uncertainty, which is what the
    belief-dependent bonuses of STRUG and the entropy baselines correct for. A domain with
    ``heuristic_return(state, depth, rng)`` (the same value, the same draws, without stepping) computes it
    itself when ``rng`` is a ``FastRandom``.
    """
    if type(rng) is FastRandom:
        fast = getattr(domain, "heuristic_return", None)
        if fast is not None:
            return fast(state, depth, rng)
    return execute_plan(domain, domain.heuristic_plan(state, depth), state, rng)


def check_rollout(name: str, rollout: str, valid: tuple[str, ...] = ("random", "heuristic")) -> None:
    """Fail on a rollout policy name outside ``valid``."""
    if rollout not in valid:
        raise ValueError(f"{name}.rollout must be one of {valid}, got {rollout!r}")


def require_heuristic(domain: POMDP, rollout: str) -> None:
    """Fail at construction if the rollout needs the domain's ``heuristic_plan`` and there is none."""
    if rollout in ("heuristic", "belief_heuristic") and not callable(getattr(domain, "heuristic_plan", None)):
        raise ValueError(f"rollout={rollout!r} but domain {domain.info.name} has no heuristic_plan")
