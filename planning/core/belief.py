"""Weighted particle beliefs."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from planning.core.pomdp import State


@dataclass
class ParticleBelief:
    """A weighted set of state particles. ``weights`` are non-negative and need not be normalized.

    Treated as immutable by solvers and updaters: operations return new beliefs.

    ``steps_left`` is the number of decisions the episode still allows, this one included (None:
    unknown). Time to go is part of a finite-horizon problem's information state that the agent knows
    exactly, so it travels with the belief: the planner's signature stays ``plan(belief, rng)`` and the
    generative model needs no clock in its state. ``run_episode`` sets it; the updater decrements it.
    """

    particles: list[State]
    weights: np.ndarray = field(default=None)  # type: ignore[assignment]
    steps_left: int | None = None

    def __post_init__(self) -> None:
        if len(self.particles) == 0:
            raise ValueError("ParticleBelief needs at least one particle")
        if self.weights is None:
            self.weights = np.ones(len(self.particles))
        self.weights = np.asarray(self.weights, dtype=float)
        if self.weights.shape != (len(self.particles),):
            raise ValueError(f"weights shape {self.weights.shape} != ({len(self.particles)},)")
        if not np.all(np.isfinite(self.weights)) or np.any(self.weights < 0) or self.weights.sum() <= 0:
            raise ValueError("ParticleBelief weights must be finite, non-negative and not all zero")
        if self.steps_left is not None and self.steps_left < 0:
            raise ValueError(f"ParticleBelief.steps_left must be >= 0 or None, got {self.steps_left}")

    def __len__(self) -> int:
        return len(self.particles)

    @classmethod
    def from_sampler(cls, sampler: Callable[[object], State], n: int, rng) -> "ParticleBelief":
        """``n`` equally weighted draws of ``sampler(rng)``."""
        if n < 1:
            raise ValueError(f"number of particles must be >= 1, got {n}")
        return cls([sampler(rng) for _ in range(n)])

    @property
    def probabilities(self) -> np.ndarray:
        """Normalized weights, shape (N,)."""
        return self.weights / self.weights.sum()

    def effective_sample_size(self) -> float:
        """Kish's ESS = (sum w)^2 / sum w^2."""
        w = self.weights
        return float(w.sum() ** 2 / np.dot(w, w))

    def sample(self, rng) -> State:
        """One particle drawn in proportion to its weight."""
        p = self.probabilities
        return self.particles[int(np.searchsorted(np.cumsum(p), rng.random() * 1.0, side="right").clip(0, len(p) - 1))]

    def resample(self, n: int, rng) -> "ParticleBelief":
        """Systematic resampling to ``n`` equally weighted particles (low variance)."""
        cumulative = np.cumsum(self.probabilities)
        positions = (rng.random() + np.arange(n)) / n
        idx = np.searchsorted(cumulative, positions, side="right").clip(0, len(self.particles) - 1)
        return ParticleBelief([self.particles[i] for i in idx], steps_left=self.steps_left)

    def planning_horizon(self, max_depth: int) -> int:
        """The deepest a search from this belief should look: ``max_depth`` capped by ``steps_left``."""
        return max_depth if self.steps_left is None else max(1, min(max_depth, self.steps_left))

    def map_state(self) -> State:
        """The particle with the largest weight (the most likely hypothesis)."""
        return self.particles[int(np.argmax(self.weights))]

    def mean(self, feature: Callable[[State], Sequence[float]]) -> np.ndarray:
        """Weighted mean of ``feature(state)`` over particles."""
        values = np.array([feature(s) for s in self.particles], dtype=float)
        return self.probabilities @ values


def weight_entropy(weights: Sequence[float]) -> float:
    """Shannon entropy (nats) of normalized ``weights``; 0 for a single non-zero weight."""
    w = np.asarray(weights, dtype=float)
    w = w[w > 0]
    p = w / w.sum()
    return float(-(p * np.log(p)).sum())


def cumulative_weights(weights: Sequence[float]) -> list[float]:
    """Running sums of ``weights`` as a plain list (for bisection in hot loops)."""
    total, out = 0.0, []
    for w in weights:
        total += float(w)
        out.append(total)
    return out
