"""Belief-entropy reduction bonus beta * (H(b) - H(b')) for the entropy-regularized baseline.

Estimator (stated, as the issue asks): H is the entropy of the root-particle weights pooled on a fixed
grid of the particles' current states -- every float in a state is binned to a multiple of ``bin_width``
(``discretize_observation``) and discrete components are kept as they are. For beliefs over discrete or
static latent variables (tiger) this is exactly the entropy of the particle weights over distinct states;
for continuous states (lightdark) it is a weighted-histogram estimate on a fixed grid.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from planning.core.belief import weight_entropy
from planning.core.belief_reward import RootParticles, UncertaintyReduction, sample_root_particles
from planning.core.observations import discretize_observation
from planning.core.pomdp import POMDP, has_obs_likelihood


def histogram_entropy(b: RootParticles, bin_width: float) -> float:
    """Entropy (nats) of ``b``'s weights pooled by the fixed-grid bin of each particle's state."""
    mass: dict = defaultdict(float)
    for state, w in zip(b.states, b.weights):
        mass[discretize_observation(state, bin_width)] += float(w)
    return weight_entropy(list(mass.values()))


def histogram_mode(b: RootParticles, bin_width: float):
    """A particle from the grid bin holding the most weight (the belief's mode on that grid)."""
    mass: dict = defaultdict(float)
    members: dict = defaultdict(list)
    for j, (state, w) in enumerate(zip(b.states, b.weights)):
        key = discretize_observation(state, bin_width)
        mass[key] += float(w)
        members[key].append(j)
    best = max(mass, key=mass.get)
    weights = b.weights
    return b.states[max(members[best], key=lambda j: weights[j])]


@dataclass
class EntropyBonus(UncertaintyReduction):
    """beta * (H(b) - H(b')): positive when an observation concentrates the belief."""

    num_particles: int = 20
    bin_width: float = 0.5

    def root_particles(self, belief, rng) -> RootParticles:
        return sample_root_particles(belief, self.num_particles, rng)

    def uncertainty(self, b: RootParticles) -> float:
        return histogram_entropy(b, self.bin_width)


def validate_entropy_fields(config) -> None:
    """Check a solver config's entropy-bonus fields (beta, num_belief_particles, entropy_bin)."""
    name = config.solver_name
    if config.beta < 0:
        raise ValueError(f"{name}.beta must be >= 0, got {config.beta}")
    if config.num_belief_particles < 1:
        raise ValueError(f"{name}.num_belief_particles must be >= 1, got {config.num_belief_particles}")
    if not config.entropy_bin > 0:
        raise ValueError(f"{name}.entropy_bin must be > 0, got {config.entropy_bin}")


def entropy_bonus_for(domain: POMDP, config) -> EntropyBonus:
    """The entropy bonus a solver config describes, once the domain is known to have the likelihood it needs."""
    if not has_obs_likelihood(domain):
        raise ValueError(f"{config.solver_name} needs {domain.info.name}.obs_log_likelihood")
    return EntropyBonus(
        domain,
        beta=config.beta,
        observation_samples=config.observation_samples,
        num_particles=config.num_belief_particles,
        bin_width=config.entropy_bin,
    )
