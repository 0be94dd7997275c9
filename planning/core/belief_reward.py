"""Belief-dependent rewards R(s, a, b, b') that a solver adds to the domain reward.

A tree search cannot afford a full belief per node, so a belief-dependent reward works on its own
summary of the node's belief: ``root_belief`` makes the summary at the root, ``next_belief`` the child's
summary after (action, obs), and ``__call__(state, action, b, b_next)`` the reward. ``RootParticles``
is the summary STRUG's eq. 8 needs and entropy bonuses can use: the M root particles, each carried along
the node's action history, weighted by prior times the likelihood of the node's observation history.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP, has_obs_likelihood
from planning.core.spaces import Action


class BeliefDependentReward(Protocol):
    """R(s, a, b, b') over a summary type B of tree beliefs."""

    def root_belief(self, belief: ParticleBelief, rng) -> Any: ...

    def next_belief(self, b: Any, action: Action, obs, rng) -> Any: ...

    def __call__(self, state, action: Action, b: Any, b_next: Any) -> float: ...


@dataclass(frozen=True)
class RootParticles:
    """M root particles carried along a history. ``log_weights`` = log prior + log Z(o_1..t | x_j)."""

    states: tuple
    log_weights: np.ndarray

    @property
    def weights(self) -> np.ndarray:
        """Normalized weights over the M root particles, shape (M,); uniform if all are -inf."""
        lw = self.log_weights
        top = np.max(lw)
        if not math.isfinite(top):
            return np.full(len(lw), 1.0 / len(lw))
        w = np.exp(lw - top)
        return w / w.sum()


def sample_root_particles(belief: ParticleBelief, m: int, rng) -> RootParticles:
    """Draw ``m`` particles from ``belief`` (equal prior weights after the draw)."""
    if m < 1:
        raise ValueError(f"number of root particles must be >= 1, got {m}")
    drawn = belief.resample(m, rng)
    return RootParticles(tuple(drawn.particles), np.zeros(m))


def advance_root_particles(domain: POMDP, b: RootParticles, action: Action, obs, rng) -> RootParticles:
    """Carry each root particle through ``action`` and weight it by Z(obs | s', action).

    Needs the domain's ``obs_log_likelihood``; the latent parameters are assumed static (STRUG's first
    assumption), so carrying each particle forward with one sampled transition keeps its identity.
    """
    if not has_obs_likelihood(domain):
        raise TypeError(f"{domain.info.name} has no obs_log_likelihood; belief-dependent rewards need it")
    step, loglik = domain.step, domain.obs_log_likelihood
    states = []
    log_w = b.log_weights.copy()
    for j, s in enumerate(b.states):
        if domain.is_terminal(s):
            states.append(s)
            continue
        sp = step(s, action, rng).next_state
        states.append(sp)
        log_w[j] += loglik(obs, sp, action)
    return RootParticles(tuple(states), log_w)

