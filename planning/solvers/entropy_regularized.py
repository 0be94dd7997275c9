"""Entropy Regularized baseline: the STRUG search (POMCPOW + HPW) with the bonus beta * (H(b) - H(b')),
belief-entropy reduction instead of task-relevant-uncertainty reduction (eq. 3 in its incremental form).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP
from planning.solvers.entropy_bonus import entropy_bonus_for, validate_entropy_fields
from planning.solvers.macro import macro_model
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
        validate_entropy_fields(self)


class EntropyRegularized:
    """``plan(belief, rng) -> (action, info)``."""

    def __init__(self, domain: POMDP, config: EntropyRegularizedConfig = EntropyRegularizedConfig()) -> None:
        self.domain = domain
        self.config = config
        bonus = entropy_bonus_for(macro_model(domain, config.max_repeat), config)  # steps macros too
        self.search = POMCPOW(domain, config, belief_reward=bonus)

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict]:
        return self.search.plan(belief, rng)
