"""Per-particle determinized planning for STRUG: a max-reward open-loop plan on one particle taken as
the true state, with the model's noise fixed.

Noise is fixed by a *tape*: step ``t`` of a plan always reads the same pre-drawn uniforms and normals, so
the determinized model is deterministic while every number still comes from an explicit generator.
A domain may supply ``heuristic_plan(state, max_steps) -> list[action]``; otherwise a generic planner,
UCT on the determinized model over the action schema, keeps the best action sequence it simulated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planning.core.pomdp import POMDP
from planning.core.spaces import finite_actions

_TAPE_WIDTH = 16


class TapeRandom:
    """Replays row ``t`` of fixed uniform and normal tapes; call ``at(t)`` before each step."""

    __slots__ = ("_u", "_n", "_row", "_ui", "_ni")

    def __init__(self, rng: np.random.Generator, horizon: int) -> None:
        self._u = rng.random((horizon + 1, _TAPE_WIDTH)).tolist()
        self._n = rng.standard_normal((horizon + 1, _TAPE_WIDTH)).tolist()
        self._row = 0
        self._ui = 0
        self._ni = 0

    def at(self, t: int) -> "TapeRandom":
        self._row = min(t, len(self._u) - 1)
        self._ui = 0
        self._ni = 0
        return self

    def random(self) -> float:
        row = self._u[self._row]
        value = row[self._ui % _TAPE_WIDTH]
        self._ui += 1
        return value

    def standard_normal(self) -> float:
        row = self._n[self._row]
        value = row[self._ni % _TAPE_WIDTH]
        self._ni += 1
        return value

    def normal(self, loc: float = 0.0, scale: float = 1.0) -> float:
        return loc + scale * self.standard_normal()

    def integers(self, high: int) -> int:
        return min(int(self.random() * high), high - 1)


@dataclass(frozen=True)
class DeterminizedPlannerConfig:
    """The generic per-particle planner (used when a domain has no ``heuristic_plan``)."""

    sims: int = 300
    """UCT simulations on the determinized model per particle."""
    action_values: int = 5
    """Grid values per continuous action parameter."""
    ucb_c: float = 10.0
    """UCT exploration constant."""


def determinized_plan(domain: POMDP, state, horizon: int, rng: np.random.Generator,
                      config: DeterminizedPlannerConfig = DeterminizedPlannerConfig(),
                      use_heuristic: bool = True) -> list[tuple]:
    """A maximum-reward open-loop plan from ``state`` (at most ``horizon`` actions)."""
    heuristic = getattr(domain, "heuristic_plan", None)
    if use_heuristic and heuristic is not None:
        return list(heuristic(state, horizon))[:horizon]
    return _uct_plan(domain, state, horizon, TapeRandom(rng, horizon), rng, config)


def _uct_plan(domain, state, horizon, tape, rng, config) -> list[tuple]:
    actions = list(finite_actions(domain.action_schema, config.action_values))
    gamma = domain.info.discount
    stats: dict[tuple, list] = {}  # action-sequence prefix -> [n, q] of its children
    best_return, best_plan = -math.inf, []
    for _ in range(config.sims):
        s, prefix, total, discount, done = state, (), 0.0, 1.0, False
        trail: list[tuple[tuple, int, float]] = []
        for t in range(horizon):
            node = stats.get(prefix)
            if node is None:  # leaf: random rollout on the tape
                a = actions[rng.integers(len(actions))]
                stats[prefix] = [[0, 0.0] for _ in actions]
                idx = actions.index(a)
            else:
                idx = _uct_index(node, config.ucb_c)
                a = actions[idx]
            s, _, r, done = domain.step(s, a, tape.at(t))
            trail.append((prefix, idx, total))
            total += discount * r
            discount *= gamma
            prefix = prefix + (a,)
            if done:
                break
        if total > best_return:
            best_return, best_plan = total, list(prefix)
        for node_prefix, idx, before in trail:
            cell = stats[node_prefix][idx]
            cell[0] += 1
            cell[1] += ((total - before) - cell[1]) / cell[0]
    return best_plan


def _uct_index(cells: list, c: float) -> int:
    n_total = sum(cell[0] for cell in cells)
    log_n = math.log(n_total) if n_total > 0 else 0.0
    best, best_score = 0, -math.inf
    for i, (n, q) in enumerate(cells):
        if n == 0:
            return i
        score = q + c * math.sqrt(log_n / n)
        if score > best_score:
            best, best_score = i, score
    return best
