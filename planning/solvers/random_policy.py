"""The Random baseline: a uniformly random action from the schema, whatever the belief."""
from __future__ import annotations

from dataclasses import dataclass

from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP


@dataclass(frozen=True)
class RandomConfig:
    """The Random baseline has no hyperparameters; ``num_sims`` is accepted so budgets sweep uniformly."""

    num_sims: int | None = None
    """Ignored (kept so one ``solver.num_sims=`` override applies to every solver)."""
    rollout: str = "random"
    """Ignored (kept so one ``solver.rollout=`` override applies to every solver)."""
    max_repeat: int = 1
    """Ignored (kept so one ``solver.max_repeat=`` override applies to every solver)."""

    def __post_init__(self) -> None:
        if self.num_sims is not None and self.num_sims < 1:
            raise ValueError(f"random.num_sims must be >= 1 (or None), got {self.num_sims}")


class RandomPolicy:
    """``plan(belief, rng) -> (action, info)`` with a uniformly random action."""

    def __init__(self, domain: POMDP, config: RandomConfig = RandomConfig()) -> None:
        self.domain = domain
        self.config = config

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict]:
        return self.domain.action_schema.sample(rng), {"simulations": 0}
