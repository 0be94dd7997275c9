"""POMCP with a generous budget plays tiger within a statistically sound tolerance of the exact optimum."""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.simulate import run_episode
from planning.core.updater import ParticleFilter, ParticleFilterConfig
from planning.domains import make_domain
from planning.domains.exact import exact_value
from planning.solvers.registry import make_solver


@pytest.mark.slow
def test_pomcp_reaches_the_exact_tiger_value():
    tiger = make_domain("tiger")
    returns = []
    for i in range(1500):
        world, agent, init = (np.random.default_rng(s) for s in np.random.SeedSequence([7, i]).spawn(3))
        belief = ParticleBelief.from_sampler(tiger.sample_initial_state, 300, init)
        planner = make_solver("pomcp", tiger, num_sims=1000)
        updater = ParticleFilter(tiger, ParticleFilterConfig(n_particles=300))
        returns.append(run_episode(tiger, planner, updater, belief, world, agent).discounted_return)
    mean, se = float(np.mean(returns)), float(np.std(returns, ddof=1) / np.sqrt(len(returns)))
    optimum = exact_value("tiger")  # 5.673 (belief-grid value iteration, checked against closed forms)
    # Sampling error: 3 standard errors (about 0.5 here). Search error: POMCP at this budget plays
    # "listen once, open", worth 5.65, i.e. 0.02 below the optimum; allow 0.1 for it.
    assert abs(mean - optimum) <= 3 * se + 0.1, (mean, se, optimum)
