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
from planning.solvers.macro import primitive_of


def commits(domain: POMDP, action) -> bool:
    """Whether ``action`` is irreversible in ``domain`` (its optional ``irreversible(action)``; a macro as
    its primitive). STRUG assumes information is gathered by reversible actions (the paper's first stated
    limit): what an irreversible action reveals arrives with the commitment, and its value is already in
    the action's own reward."""
    irreversible = getattr(domain, "irreversible", None)
    return bool(irreversible(primitive_of(action))) if callable(irreversible) else False


class NoBonusForCommitments:
    """A TRU bonus that pays nothing for irreversible actions, so a gamble (an Open on a hypothesis the
    belief barely supports) is not also paid for the certainty its success would bring."""

    def expected(self, b, action, rng) -> float:
        return 0.0 if commits(self.domain, action) else super().expected(b, action, rng)

    def __call__(self, state, action, b, b_next) -> float:
        return 0.0 if commits(self.domain, action) else super().__call__(state, action, b, b_next)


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
class TRUBonus(NoBonusForCommitments, UncertaintyReduction):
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


def node_compatibility_matrix(domain: POMDP, states, plan_indices, horizon: int, rng) -> np.ndarray:
    """S at a tree node, from the node's own particles (eq. 7's S_b' rather than the root's S_b0).

    The particles ``plan_indices`` get the domain's ``heuristic_plan`` from their *current* state (so a
    belief collapsed by the dynamics plans alike), each executed once from every particle. Returns
    (len(plan_indices), len(states)). Eq. 6 sums over plans without weights, so a fixed subset of the M
    plan particles, the same at every node, estimates its mean over plans (``tru_mean_over_plans``) at
    len(plan_indices) * M plan executions instead of M^2 -- and, being the same subset at b and b', keeps
    the difference TRU(b) - TRU(b') free of the subset's own sampling noise.
    """
    plans = [domain.heuristic_plan(states[i], horizon) for i in plan_indices]
    S = np.empty((len(plans), len(states)))
    for i, plan in enumerate(plans):
        for j, state in enumerate(states):
            S[i, j] = execute_plan(domain, plan, state, rng)
    return S


@dataclass
class NodeTRUBonus(NoBonusForCommitments, UncertaintyReduction):
    """beta * (TRU(b) - TRU(b')) with TRU recomputed on each node's own particles (eq. 7).

    Eq. 8 reweights the root particles and reuses the root's S, which assumes the latent state is static.
    Where it moves, belief changes through the dynamics as well (moves that clip at a wall put every
    particle at the wall, with no observation at all): only a matrix built on the node's carried
    particles, at their current states, sees that. ``uncertainty`` here rebuilds it for every belief it
    is asked about, so the bonus of (b, b') compares like with like.
    """

    root: RootParticles = None  # type: ignore[assignment]
    plan_indices: tuple = ()
    """Which of the M carried particles plan at every node (chosen once per decision)."""
    horizon: int = 40
    rng: object = None
    """Draws for the plan executions (the decision's generator) where ``noise_seed`` is None."""
    unbiased: bool = True
    noise_seed: int | None = None
    """Seed of the plan executions' noise, reused for every belief (common random numbers): TRU(b) and
    TRU(b') then differ by what the beliefs differ in, not by independent execution noise, which the
    search's max over many children would otherwise farm as bonus. None: draws from ``rng``."""

    def root_particles(self, belief, rng) -> RootParticles:
        return self.root

    def uncertainty(self, b: RootParticles) -> float:
        rng = self.rng if self.noise_seed is None else np.random.default_rng(self.noise_seed)
        S = node_compatibility_matrix(self.domain, b.states, self.plan_indices, self.horizon, rng)
        return task_relevant_uncertainty(S, b.weights, self.unbiased)
