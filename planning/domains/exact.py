"""Exact optimal values of the tiger domains, for checking solvers against (POMDPs.jl-style exact tests).

Both tiger domains have a one-dimensional belief, p = P(tiger left), plus for ``extended_tiger`` the listen
counter, which the agent knows (it is deterministic). ``belief_grid_value`` runs finite-horizon
(``max_steps``), discounted value iteration on a grid over p with linear interpolation between grid
points. Because V is convex in p, interpolation can only over-estimate, and the error shrinks with the grid.

``lattice_value`` is the exact counterpart: from b0 = 0.5 the belief after any history depends only on
the net count k = (#heard left - #heard right), so value iteration over integer k is exact; the grid
result is checked against it in the tests. ``threshold_policy_value`` evaluates, exactly, the classic
policy "listen until one side has been heard ``margin`` times more than the other, then open the other
door" -- a lower bound on V* that is tight for the default tiger.

Tiger is the ``listens_per_observation = 1`` case of ExtendedTiger throughout.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from planning.domains import make_domain
from planning.domains.extended_tiger import ExtendedTiger
from planning.domains.tiger import TIGER_REWARD, TREASURE_REWARD, Tiger

EXACT_DOMAINS = ("tiger", "extended_tiger")


@dataclass(frozen=True)
class TigerModel:
    """The numbers value iteration needs from a tiger domain."""

    listen_accuracy: float
    listen_reward: float
    listens_per_observation: int
    discount: float
    horizon: int

    @classmethod
    def of(cls, domain: Tiger | ExtendedTiger) -> "TigerModel":
        """The model of a ``Tiger`` or ``ExtendedTiger`` instance."""
        if not isinstance(domain, (Tiger, ExtendedTiger)):
            raise TypeError(f"exact values exist only for Tiger and ExtendedTiger, got {type(domain).__name__}")
        return cls(
            listen_accuracy=domain.listen_accuracy,
            listen_reward=domain.listen_reward,
            listens_per_observation=domain.listens_per_observation,
            discount=domain.info.discount,
            horizon=domain.info.max_steps,
        )


def open_value(p):
    """Expected reward of the better door to open at belief p = P(tiger left) (float or array)."""
    open_left = p * TIGER_REWARD + (1.0 - p) * TREASURE_REWARD
    open_right = p * TREASURE_REWARD + (1.0 - p) * TIGER_REWARD
    return np.maximum(open_left, open_right)


def belief_grid_value(domain: Tiger | ExtendedTiger, grid_points: int = 2001, belief: float = 0.5) -> float:
    """V*(b) with ``max_steps`` steps to go and the counter at 0, by value iteration on a belief grid.

    ``grid_points`` evenly spaced values of p in [0, 1]; values between them are linearly interpolated.
    """
    if grid_points < 2:
        raise ValueError(f"grid_points must be >= 2, got {grid_points}")
    m = TigerModel.of(domain)
    a = m.listen_accuracy
    p = np.linspace(0.0, 1.0, grid_points)
    heard_left = p * a + (1.0 - p) * (1.0 - a)  # P(o = left | p)
    heard_right = 1.0 - heard_left
    with np.errstate(divide="ignore", invalid="ignore"):
        # Where an observation has probability 0 its posterior is irrelevant; any p in [0, 1] will do.
        post_left = np.where(heard_left > 0, p * a / heard_left, p)
        post_right = np.where(heard_right > 0, p * (1.0 - a) / heard_right, p)
    opened = open_value(p)
    last = m.listens_per_observation - 1
    values = [np.zeros(grid_points) for _ in range(m.listens_per_observation)]  # values[c]: counter c
    for _ in range(m.horizon):
        heard = heard_left * np.interp(post_left, p, values[0]) + heard_right * np.interp(post_right, p, values[0])
        new = []
        for c in range(m.listens_per_observation):
            future = heard if c == last else values[c + 1]
            new.append(np.maximum(opened, m.listen_reward + m.discount * future))
        values = new
    return float(np.interp(belief, p, values[0]))


def _belief_of_count(k: int, accuracy: float) -> float:
    """P(tiger left) from b0 = 0.5 after hearing ``left`` k more times than ``right``."""
    ratio = ((1.0 - accuracy) / accuracy) ** abs(k)
    p = 1.0 / (1.0 + ratio)
    return p if k >= 0 else 1.0 - p


def _lattice_iteration(m: TigerModel, margin: int | None) -> float:
    """Finite-horizon DP over (steps to go, net count k, counter c) from b0 = 0.5, counter 0.

    ``margin=None`` maximizes (V*); an integer evaluates the threshold policy with that margin.
    """
    a, gamma, n = m.listen_accuracy, m.discount, m.listens_per_observation
    ks = range(-m.horizon, m.horizon + 1)
    belief = {k: _belief_of_count(k, a) for k in range(-m.horizon - 1, m.horizon + 2)}
    values = {(k, c): 0.0 for k in ks for c in range(n)}
    for _ in range(m.horizon):
        new = {}
        for k in ks:
            p = belief[k]
            opened = max(p * TIGER_REWARD + (1 - p) * TREASURE_REWARD, p * TREASURE_REWARD + (1 - p) * TIGER_REWARD)
            for c in range(n):
                if c < n - 1:
                    future = values[(k, c + 1)]
                else:
                    left = p * a + (1 - p) * (1 - a)
                    # k +- 1 can leave the lattice only with more heard listens than steps; weight 0 then.
                    future = left * values.get((k + 1, 0), 0.0) + (1 - left) * values.get((k - 1, 0), 0.0)
                listened = m.listen_reward + gamma * future
                if margin is None:
                    new[(k, c)] = max(opened, listened)
                else:
                    new[(k, c)] = opened if abs(k) >= margin else listened
        values = new
    return values[(0, 0)]


def lattice_value(domain: Tiger | ExtendedTiger) -> float:
    """Exact V*(b0 = 0.5) with ``max_steps`` steps to go, by value iteration over the net heard count."""
    return _lattice_iteration(TigerModel.of(domain), margin=None)


def threshold_policy_value(domain: Tiger | ExtendedTiger, margin: int = 2) -> float:
    """Exact value at b0 = 0.5 of: listen until |#left - #right| heard reaches ``margin``, then open the
    door away from the side heard more (truncated at ``max_steps``)."""
    if margin < 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    return _lattice_iteration(TigerModel.of(domain), margin=margin)


@lru_cache(maxsize=None)
def _cached_value(name: str, kwargs_items: tuple) -> float:
    return belief_grid_value(make_domain(name, **dict(kwargs_items)))


def exact_value(name: str, **kwargs) -> float:
    """V*(b0) of domain ``name`` built with ``kwargs``, by belief-grid value iteration (2001 points)."""
    if name not in EXACT_DOMAINS:
        raise ValueError(f"no exact value for domain {name!r}; exact values exist for: {', '.join(EXACT_DOMAINS)}")
    return _cached_value(name, tuple(sorted(kwargs.items())))


__all__ = [
    "EXACT_DOMAINS",
    "belief_grid_value",
    "exact_value",
    "lattice_value",
    "open_value",
    "threshold_policy_value",
]
