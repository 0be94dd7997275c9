"""Active Learning baseline: first reduce belief entropy, then exploit the most likely state.

Phase 1 (while the belief's entropy is above ``entropy_threshold`` and fewer than ``phase1_max_steps``
decisions were made this episode): a short-horizon POMCPOW search whose only reward is the entropy
reduction beta * (H(b) - H(b')), on the domain with its task reward removed and every episode-ending
transition penalized (an information phase must not end the episode).
Phase 2: POMCPOW with the task reward on the belief's mode (``histogram_mode``) taken as the true state.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

from planning.core.belief import ParticleBelief
from planning.core.belief_reward import sample_root_particles
from planning.core.pomdp import POMDP, StepResult
from planning.solvers.entropy_bonus import (
    entropy_bonus_for,
    histogram_entropy,
    histogram_mode,
    validate_entropy_fields,
)
from planning.solvers.macro import macro_model
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig


@dataclass(frozen=True)
class ActiveLearningConfig(POMCPOWConfig):
    """Hyperparameters of ``solver=active_learning``; search fields (both phases) as POMCPOW's."""

    solver_name: ClassVar[str] = "active_learning"

    hpw: bool = True
    """Hierarchical Progressive Widening in both phases."""
    beta: float = 10.0
    """Weight of the entropy-reduction reward in phase 1."""
    entropy_threshold: float = 0.3
    """Phase 1 ends once the belief entropy (nats, histogram estimate) is below this."""
    phase1_max_steps: int = 20
    """Phase 1 ends after this many decisions in an episode."""
    phase1_depth: int = 15
    """Search depth of the phase-1 information search."""
    terminal_penalty: float = 10.0
    """Phase-1 penalty for a transition that would end the episode."""
    num_belief_particles: int = 20
    """Particles carried through the tree to estimate entropy."""
    entropy_bin: float = 0.5
    """Grid width for continuous state components in the histogram entropy estimate."""

    def __post_init__(self) -> None:
        super().__post_init__()
        validate_entropy_fields(self)
        for name in ("terminal_penalty", "entropy_threshold"):
            if getattr(self, name) < 0:
                raise ValueError(f"active_learning.{name} must be >= 0, got {getattr(self, name)}")
        if self.phase1_depth < 1:
            raise ValueError(f"active_learning.phase1_depth must be >= 1, got {self.phase1_depth}")
        if self.phase1_max_steps < 0:
            raise ValueError(f"active_learning.phase1_max_steps must be >= 0, got {self.phase1_max_steps}")


class InformationOnly:
    """``domain`` with its task reward replaced by 0 and episode-ending transitions penalized."""

    def __init__(self, domain: POMDP, terminal_penalty: float) -> None:
        self.domain = domain
        self.info = domain.info
        self.action_schema = domain.action_schema
        self.penalty = -terminal_penalty
        self.obs_log_likelihood = domain.obs_log_likelihood
        self.sample_initial_state = domain.sample_initial_state
        self.is_terminal = domain.is_terminal

    def step(self, state, action, rng) -> StepResult:
        sp, obs, _, done = self.domain.step(state, action, rng)
        return StepResult(sp, obs, self.penalty if done else 0.0, done)


class ActiveLearning:
    """``plan(belief, rng) -> (action, info)``; ``reset()`` starts a new episode's phase 1."""

    def __init__(self, domain: POMDP, config: ActiveLearningConfig = ActiveLearningConfig()) -> None:
        self.domain = domain
        self.config = config
        bonus = entropy_bonus_for(macro_model(domain, config.max_repeat), config)  # steps macros too
        # Phase 1 rolls out at random: the task heuristic says nothing about information.
        info_search = POMCPOWConfig(**{**_search_fields(config), "max_depth": config.phase1_depth, "rollout": "random"})
        self.explore = POMCPOW(InformationOnly(domain, config.terminal_penalty), info_search, belief_reward=bonus)
        self.exploit = POMCPOW(domain, POMCPOWConfig(**_search_fields(config)))
        self.steps = 0

    def reset(self) -> None:
        self.steps = 0

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict]:
        cfg = self.config
        root = sample_root_particles(belief, cfg.num_belief_particles, rng)
        entropy = histogram_entropy(root, cfg.entropy_bin)
        phase = 1 if (entropy > cfg.entropy_threshold and self.steps < cfg.phase1_max_steps) else 2
        self.steps += 1
        if phase == 1:
            action, info = self.explore.plan(belief, rng)
        else:
            mode = histogram_mode(root, cfg.entropy_bin)
            action, info = self.exploit.plan(ParticleBelief([mode], steps_left=belief.steps_left), rng)
        info.update(phase=phase, belief_entropy=entropy)
        return action, info


def _search_fields(config: POMCPOWConfig) -> dict:
    return {f.name: getattr(config, f.name) for f in fields(POMCPOWConfig)}
