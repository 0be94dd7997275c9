"""Entropy Regularized baseline: the STRUG search (POMCPOW + HPW) with the bonus beta * (H(b) - H(b')),
belief-entropy reduction instead of task-relevant-uncertainty reduction (eq. 3 in its incremental form).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP, has_obs_likelihood
from planning.solvers.entropy_bonus import EntropyBonus
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig


@dataclass(frozen=True)
class EntropyRegularizedConfig(POMCPOWConfig):
    """Hyperparameters of ``solver=entropy_regularized``; search fields as POMCPOW's."""

    solver_name: ClassVar[str] = "entropy_regularized"

    hpw: bool = True
    """Hierarchical Progressive Widening, as STRUG."""
    beta: float = 10.0
    """Weight of the entropy-reduction bonus."""
    num_belief_particles: int = 20
    """Root particles carried through the tree to estimate H at each node."""
    entropy_bin: float = 0.5
    """Grid width for continuous state components in the histogram entropy estimate."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.beta < 0:
            raise ValueError(f"entropy_regularized.beta must be >= 0, got {self.beta}")
        if self.num_belief_particles < 1:
            raise ValueError(f"entropy_regularized.num_belief_particles must be >= 1, got {self.num_belief_particles}")
        if not self.entropy_bin > 0:
            raise ValueError(f"entropy_regularized.entropy_bin must be > 0, got {self.entropy_bin}")


class EntropyRegularized:
    """``plan(belief, rng) -> (action, info)``."""

    def __init__(self, domain: POMDP, config: EntropyRegularizedConfig = EntropyRegularizedConfig()) -> None:
        if not has_obs_likelihood(domain):
            raise ValueError(f"entropy_regularized needs {domain.info.name}.obs_log_likelihood")
        self.domain = domain
        self.config = config
        bonus = EntropyBonus(
            domain,
            beta=config.beta,
            observation_samples=config.observation_samples,
            num_particles=config.num_belief_particles,
            bin_width=config.entropy_bin,
        )
        self.search = POMCPOW(domain, config, belief_reward=bonus)

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict]:
        return self.search.plan(belief, rng)
