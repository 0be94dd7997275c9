"""Particle-filter belief updaters: rejection for discrete observations, likelihood weighting otherwise.

Depletion (no particle explains the observation) is a handled case: the updater *reinvigorates* the
belief, from the domain's ``reinvigorate(action, obs, n, rng)`` if it has one, else by keeping the
propagated particles with uniform weights, and reports it in ``UpdateInfo.depleted``.

The hook's contract: its states are draws from an approximate posterior given ``obs`` alone (they already
follow the reading), so they get equal weights. Weighting them by Z(obs | s) as well would count the
observation twice: on lightdark1d at obs = 2 it shrinks the belief's spread from the proposal's 2.1 to 1.3
(docs/results.md, issue 20).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP, Observation, has_obs_likelihood
from planning.core.spaces import Action


@dataclass(frozen=True)
class ParticleFilterConfig:
    """Hyperparameters of the particle-filter updater."""

    n_particles: int = 1000
    """Particles kept after each update."""
    resample_ess_fraction: float = 0.5
    """Likelihood weighting resamples when ESS < this fraction of the particle count."""
    max_tries_factor: int = 20
    """Rejection sampling draws at most this many times the particle count."""
    min_ess: float = 1.0 + 1e-9
    """Below this effective sample size after weighting, the belief counts as depleted."""

    def __post_init__(self) -> None:
        if self.n_particles < 1:
            raise ValueError(f"updater.n_particles must be >= 1, got {self.n_particles}")
        if not 0.0 <= self.resample_ess_fraction <= 1.0:
            raise ValueError(f"updater.resample_ess_fraction must be in [0, 1], got {self.resample_ess_fraction}")
        if self.max_tries_factor < 1:
            raise ValueError(f"updater.max_tries_factor must be >= 1, got {self.max_tries_factor}")


@dataclass(frozen=True)
class UpdateInfo:
    """What happened in one belief update."""

    depleted: bool
    effective_sample_size: float
    accepted: int


class ParticleFilter:
    """``update(belief, action, obs, rng) -> (belief', info)``; never mutates its inputs."""

    def __init__(self, domain: POMDP, config: ParticleFilterConfig = ParticleFilterConfig()) -> None:
        self.domain = domain
        self.config = config
        self.weighted = has_obs_likelihood(domain) and domain.info.continuous_observations

    def update(self, belief: ParticleBelief, action: Action, obs: Observation, rng) -> tuple[ParticleBelief, UpdateInfo]:
        """Condition ``belief`` on taking ``action`` and observing ``obs``; one fewer step is left."""
        if self.weighted:
            new, info = self._weighting(belief, action, obs, rng)
        else:
            new, info = self._rejection(belief, action, obs, rng)
        if belief.steps_left is not None:  # ``new`` was built here, so setting the field mutates no input
            new.steps_left = max(0, belief.steps_left - 1)
        return new, info

    def _rejection(self, belief, action, obs, rng):
        n = self.config.n_particles
        step = self.domain.step
        accepted = []
        cumulative = np.cumsum(belief.probabilities)
        for _ in range(n * self.config.max_tries_factor):
            s = belief.particles[min(int(np.searchsorted(cumulative, rng.random(), side="right")), len(cumulative) - 1)]
            sp, o, _, _ = step(s, action, rng)
            if o == obs:
                accepted.append(sp)
                if len(accepted) == n:
                    break
        if not accepted:
            return self._reinvigorate(belief, action, obs, rng), UpdateInfo(True, 0.0, 0)
        if len(accepted) < n:  # keep the particle count: draw the rest from the accepted ones
            accepted.extend(accepted[rng.integers(len(accepted))] for _ in range(n - len(accepted)))
        return ParticleBelief(accepted), UpdateInfo(False, float(n), len(set(map(id, accepted))))

    def _weighting(self, belief, action, obs, rng):
        cfg = self.config
        if belief.effective_sample_size() < cfg.resample_ess_fraction * len(belief) or len(belief) != cfg.n_particles:
            belief = belief.resample(cfg.n_particles, rng)
        with np.errstate(divide="ignore"):
            log_w = np.log(belief.probabilities)
        states = []
        for i, s in enumerate(belief.particles):
            sp, _, _, _ = self.domain.step(s, action, rng)
            states.append(sp)
            log_w[i] += self.domain.obs_log_likelihood(obs, sp, action)
        top = np.max(log_w)
        if not math.isfinite(top):
            return self._reinvigorate(belief, action, obs, rng), UpdateInfo(True, 0.0, 0)
        new = ParticleBelief(states, np.exp(log_w - top))
        ess = new.effective_sample_size()
        if ess < cfg.min_ess and hasattr(self.domain, "reinvigorate"):
            return self._reinvigorate(belief, action, obs, rng), UpdateInfo(True, ess, 1)
        return new, UpdateInfo(False, ess, int(np.count_nonzero(new.weights)))

    def _reinvigorate(self, belief, action, obs, rng) -> ParticleBelief:
        n = self.config.n_particles
        fn = getattr(self.domain, "reinvigorate", None)
        if fn is not None:
            return ParticleBelief(list(fn(action, obs, n, rng)))
        # No domain hook: ignore the unexplained observation rather than collapse to nothing.
        propagated = [self.domain.step(s, action, rng).next_state for s in belief.resample(n, rng).particles]
        return ParticleBelief(propagated)
