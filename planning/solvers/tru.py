"""Task-relevant uncertainty (STRUG, Section IV-A/B): the plan compatibility matrix and TRU.

``S[i, j]`` is the expected discounted return of particle i's open-loop plan executed from particle j
(eq. 5, Algorithm 1). TRU (eq. 6) is the b-weighted spread of each plan's value across particles, summed
over plans: zero when every particle agrees on how well every plan does, large when plans are
incompatible. With S cached at the root (eq. 8), TRU at any tree node only needs that node's weights
over the M root particles.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.core.belief_reward import RootParticles, UncertaintyReduction
from planning.core.pomdp import POMDP
from planning.solvers.common import execute_plan


def compatibility_matrix(domain: POMDP, plans: list[list[tuple]], states, rollouts: int, rng) -> np.ndarray:
    """Algorithm 1: S[i, j] = mean over ``rollouts`` runs of plan i's discounted return from state j.

    Returns shape (len(plans), len(states)). Cost: len(plans) * len(states) * rollouts plan executions.
    """
    if rollouts < 1:
        raise ValueError(f"rollouts (K) must be >= 1, got {rollouts}")
    S = np.zeros((len(plans), len(states)))
    for i, plan in enumerate(plans):
        for j, state in enumerate(states):
            S[i, j] = sum(execute_plan(domain, plan, state, rng) for _ in range(rollouts)) / rollouts
    return S


def task_relevant_uncertainty(S: np.ndarray, weights: np.ndarray, unbiased: bool = False) -> float:
    """Eq. 6: TRU = sum_j b_j sum_i (S[i, j] - sum_j' b_j' S[i, j'])^2 with b = normalized ``weights``.

    ``S``: (P, M) plan values; ``weights``: (M,) over the M root particles. ``unbiased`` divides by
    1 - sum_j b_j^2 (the weighted sample-variance correction): without it, a belief that merely keeps fewer
    effective particles shows a smaller spread -- by 1/n_eff -- though it learned nothing about the task.
    """
    b = np.asarray(weights, dtype=float)
    b = b / b.sum()
    mean = S @ b  # (P,): each plan's expected value under b
    tru = float(((S - mean[:, None]) ** 2 @ b).sum())
    if unbiased:
        concentration = float(np.dot(b, b))
        return tru / (1.0 - concentration) if concentration < 1.0 - 1e-12 else 0.0
    return tru


@dataclass
class TRUBonus(UncertaintyReduction):
    """The belief-dependent reward beta * (TRU(b) - TRU(b')) over root-particle weights (eq. 8-9).

    Sign: the paper writes E[TRU(b') - TRU(b)] added with +beta, but its text rewards *reducing*
    task-relevant uncertainty; this bonus is positive when an observation separates particles whose
    plans are incompatible, and zero when nothing is learned. S is cached from the root (eq. 8).
    """

    S: np.ndarray = None  # type: ignore[assignment]
    root: RootParticles = None  # type: ignore[assignment]
    unbiased: bool = False

    def root_particles(self, belief, rng) -> RootParticles:
        return self.root

    def uncertainty(self, b: RootParticles) -> float:
        return task_relevant_uncertainty(self.S, b.weights, self.unbiased)
