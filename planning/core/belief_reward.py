"""Belief-dependent rewards R(s, a, b, b') that a solver adds to the domain reward.

A tree search cannot afford a full belief per node, so a belief-dependent reward works on its own
summary of the node's belief: ``root_belief`` makes the summary at the root, ``next_belief`` the child's
summary after (action, obs), ``__call__(state, action, b, b_next)`` the reward of one realized
observation, and ``expected(b, action, rng)`` its expectation over the observation, E_o[R(s, a, b, b')],
which is what the searches add (eq. 7-8 define the TRU gain as that expectation; using one sampled
observation instead lets a single contradicting observation give a large negative bonus that the UCB
constant cannot overcome).

``RootParticles`` is the summary that STRUG's eq. 8 needs and that entropy bonuses use: the M root
particles, each carried along the node's action history, weighted by prior times the likelihood of the
node's observation history.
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

    def expected(self, b: Any, action: Action, rng) -> float: ...


@dataclass(frozen=True)
class RootParticles:
    """M root particles carried along a history. ``log_weights`` = log prior + log Z(o_1..t | x_j)."""

    states: tuple
    log_weights: np.ndarray

    @property
    def weights(self) -> np.ndarray:
        """Normalized weights over the M root particles, shape (M,); uniform if all are -inf."""
        return normalized(self.log_weights)


def normalized(log_weights: np.ndarray) -> np.ndarray:
    """exp(log_weights) normalized to sum 1; uniform if every entry is -inf."""
    top = np.max(log_weights)
    if not math.isfinite(top):
        return np.full(len(log_weights), 1.0 / len(log_weights))
    w = np.exp(log_weights - top)
    return w / w.sum()


def sample_root_particles(belief: ParticleBelief, m: int, rng) -> RootParticles:
    """Draw ``m`` particles from ``belief`` (equal prior weights after the draw)."""
    if m < 1:
        raise ValueError(f"number of root particles must be >= 1, got {m}")
    drawn = belief.resample(m, rng)
    return RootParticles(tuple(drawn.particles), np.zeros(m))


def _require_likelihood(domain: POMDP) -> None:
    if not has_obs_likelihood(domain):
        raise TypeError(f"{domain.info.name} has no obs_log_likelihood; belief-dependent rewards need it")


def tempered_log_weights(log_prior: np.ndarray, log_lik: np.ndarray, min_ess: float) -> np.ndarray:
    """log_prior + tau * log_lik with the largest tau in [0, 1] whose weights keep ESS >= ``min_ess``.

    With M particles a sharp observation (sigma 0.05 against a spread of 1.5) leaves one particle standing,
    whatever it says: a task-irrelevant observation then looks as informative as a relevant one. Tempering
    (as in annealed / regularized particle filters) keeps ``min_ess`` particles; ``min_ess <= 1`` is exact.
    """
    full = log_prior + log_lik
    if min_ess <= 1.0 or _ess(full) >= min_ess or not np.all(np.isfinite(log_lik)):
        return full
    lo, hi = 0.0, 1.0
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        if _ess(log_prior + mid * log_lik) >= min_ess:
            lo = mid
        else:
            hi = mid
    return log_prior + lo * log_lik


def _ess(log_weights: np.ndarray) -> float:
    w = normalized(log_weights)
    return float(1.0 / np.dot(w, w))


def advance_root_particles(domain: POMDP, b: RootParticles, action: Action, obs, rng,
                           min_ess: float = 0.0) -> RootParticles:
    """Carry each root particle through ``action`` and weight it by Z(obs | s', action).

    The latent parameters are assumed static (STRUG's first assumption), so carrying each particle
    forward with one sampled transition keeps its identity. ``min_ess`` > 1 tempers the likelihood
    (``tempered_log_weights``).
    """
    _require_likelihood(domain)
    step, loglik, terminal = domain.step, domain.obs_log_likelihood, domain.is_terminal
    states = []
    log_lik = np.zeros(len(b.states))
    for j, s in enumerate(b.states):
        if terminal(s):
            states.append(s)
            continue
        sp = step(s, action, rng).next_state
        states.append(sp)
        log_lik[j] = loglik(obs, sp, action)
    return RootParticles(tuple(states), tempered_log_weights(b.log_weights, log_lik, min_ess))


@dataclass
class UncertaintyReduction:
    """beta * (U(b) - U(b')) for an uncertainty measure U of root-particle beliefs.

    Subclasses define ``uncertainty(b: RootParticles) -> float``. Summaries are (RootParticles, U).
    Transitions that end the episode bring no usable information and earn no bonus.
    """

    domain: POMDP
    beta: float
    observation_samples: int = 8
    min_ess_fraction: float = 0.0
    """Temper observation likelihoods to keep this fraction of the root particles effective (0: exact)."""

    def uncertainty(self, b: RootParticles) -> float:  # pragma: no cover - abstract
        raise TypeError(f"{type(self).__name__} must define uncertainty()")

    def root_particles(self, belief: ParticleBelief, rng) -> RootParticles:  # pragma: no cover - abstract
        raise TypeError(f"{type(self).__name__} must define root_particles()")

    def root_belief(self, belief: ParticleBelief, rng) -> tuple[RootParticles, float]:
        root = self.root_particles(belief, rng)
        return root, self.uncertainty(root)

    def next_belief(self, b, action, obs, rng) -> tuple[RootParticles, float]:
        nxt = advance_root_particles(self.domain, b[0], action, obs, rng, self._min_ess(b[0]))
        return nxt, self.uncertainty(nxt)

    def _min_ess(self, particles: RootParticles) -> float:
        return self.min_ess_fraction * len(particles.states)

    def __call__(self, state, action, b, b_next) -> float:
        return self.beta * (b[1] - b_next[1])

    def expected(self, b, action, rng) -> float:
        """beta * (U(b) - E_o[U(b')]) under the root particles' own predictive distribution of o.

        Each particle is stepped once. Discrete observations: the expectation is exact over the distinct
        observations the particles produced, p(o) = sum_j b_j Z(o | s'_j, a). Continuous observations:
        ``observation_samples`` draws of o (a particle j ~ b, then its observation).
        """
        _require_likelihood(self.domain)
        particles, u_now = b
        if u_now == 0.0 or self.beta == 0.0:
            return 0.0
        step = self.domain.step
        moved = [step(s, action, rng) for s in particles.states]
        weights = particles.weights
        if self.domain.info.continuous_observations:
            cumulative = np.cumsum(weights)
            picks = [min(int(np.searchsorted(cumulative, rng.random(), side="right")), len(moved) - 1)
                     for _ in range(self.observation_samples)]
            candidates: dict = {}
            for j in picks:
                key = None if moved[j].done else moved[j].observation
                candidates[key] = candidates.get(key, 0.0) + 1.0 / len(picks)
        else:
            candidates = {None: float(sum(w for w, m in zip(weights, moved) if m.done))}
            for m in moved:
                if not m.done:
                    candidates.setdefault(m.observation, -1.0)  # probability filled in below
        expected_u = 0.0
        mass = 0.0
        for obs, prob in candidates.items():
            if obs is None:  # the episode ended: nothing learned
                expected_u += prob * u_now
                mass += prob
                continue
            log_lik = np.array([self.domain.obs_log_likelihood(obs, m.next_state, action) for m in moved])
            if prob < 0.0:
                prob = float(weights @ np.exp(log_lik))
            log_w = tempered_log_weights(particles.log_weights, log_lik, self._min_ess(particles))
            expected_u += prob * self.uncertainty(RootParticles(tuple(m.next_state for m in moved), log_w))
            mass += prob
        return self.beta * (u_now - expected_u / mass) if mass > 0.0 else 0.0
