"""Belief entropy and task-relevant uncertainty along an episode, measured the same way for every solver.

Entropy: the histogram estimate of ``planning.solvers.entropy_bonus`` on the belief's particles. TRU: eq. 6
with a plan compatibility matrix built for that belief (M particles, their determinized plans, K rollouts),
averaged over plans as STRUG's default does -- so a solver that never computes TRU still gets a TRU trace.
"""
from __future__ import annotations

import numpy as np

from planning.core.belief import ParticleBelief
from planning.core.belief_reward import sample_root_particles
from planning.core.pomdp import POMDP
from planning.solvers.determinize import determinized_plan
from planning.solvers.entropy_bonus import histogram_entropy
from planning.solvers.tru import compatibility_matrix, task_relevant_uncertainty


def belief_entropy(belief: ParticleBelief, m: int, bin_width: float, rng) -> float:
    """Histogram entropy (nats) of ``m`` particles drawn from ``belief``."""
    return histogram_entropy(sample_root_particles(belief, m, rng), bin_width)


def belief_tru(domain: POMDP, belief: ParticleBelief, m: int, rollouts: int, horizon: int, rng) -> float:
    """TRU (eq. 6, mean over plans) of ``belief`` from ``m`` particles and their determinized plans."""
    root = sample_root_particles(belief, m, rng)
    plans = [determinized_plan(domain, s, horizon, rng) for s in root.states]
    S = compatibility_matrix(domain, plans, root.states, rollouts, rng)
    return task_relevant_uncertainty(S, root.weights) / len(plans)


def uncertainty_trace(domain: POMDP, beliefs: list[ParticleBelief], rng, m: int = 20, rollouts: int = 5,
                      bin_width: float = 0.5) -> dict[str, list[float]]:
    """Entropy and TRU of each belief in ``beliefs`` (one per decision of an episode)."""
    horizon = domain.info.max_steps
    return {
        "entropy": [belief_entropy(b, m, bin_width, rng) for b in beliefs],
        "tru": [belief_tru(domain, b, m, rollouts, horizon, rng) for b in beliefs],
    }


def particle_cloud(belief: ParticleBelief, n: int, rng) -> np.ndarray:
    """``n`` particles of ``belief`` as an array of their float components, shape (n, d)."""
    drawn = belief.resample(n, rng).particles
    return np.array([[float(v) for v in (s if isinstance(s, tuple) else (s,)) if not isinstance(v, bool)]
                     for s in drawn])
