"""POMCPOW's inlined plain search and the fast paths it uses give the same draws and results as the
general code: ``_simulate_plain`` vs ``_simulate``, ``LightDark1D.heuristic_return`` vs stepping the
heuristic plan, and ``FastRandom``'s ``choice_index`` / ``skip_normals`` vs their definitions."""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.random_source import FastRandom
from planning.domains import make_domain
from planning.solvers.common import execute_plan, heuristic_rollout
from planning.solvers.registry import make_solver

CASES = [
    ("lightdark1d", {"ucb_c": 10.0, "rollout": "heuristic", "k_obs": 2.0, "alpha_obs": 0.05}),
    ("lightdark1d", {}),
    ("tiger", {}),
    ("lightdark2d", {}),
]


def _search(domain_name: str, overrides: dict, plain: bool, seed: int = 4):
    domain = make_domain(domain_name)
    belief = ParticleBelief.from_sampler(domain.sample_initial_state, 200, np.random.default_rng(seed))
    solver = make_solver("pomcpow", domain, num_sims=300, **overrides)
    solver.plain = solver.plain and plain
    rng = FastRandom(np.random.default_rng(seed + 1))
    action, info = solver.plan(belief, rng)
    info.pop("seconds")
    return solver, action, info, (rng.random(), rng.standard_normal())


@pytest.mark.parametrize("domain_name,overrides", CASES)
def test_plain_search_equals_general_search(domain_name, overrides):
    solver, action, info, after = _search(domain_name, overrides, plain=True)
    if domain_name != "lightdark2d":  # lightdark2d's schema has continuous parameters: the general path
        assert solver.plain
    _, action_general, info_general, after_general = _search(domain_name, overrides, plain=False)
    assert action == action_general
    assert info == info_general  # tree size, depth, every root visit count and value, bit for bit
    assert after == after_general  # the generator is left where the general search leaves it


@pytest.mark.parametrize("depth", [0, 1, 2, 3, 5, 10, 50])
def test_lightdark1d_heuristic_return_equals_stepping_the_plan(depth):
    domain = make_domain("lightdark1d")
    states = [(y, False) for y in np.random.default_rng(0).normal(2.0, 4.0, 200)]
    states += [(0.0, False), (0.5, False), (-0.5, False), (1.5, True), (30.0, False)]
    fast, slow = FastRandom(np.random.default_rng(1)), FastRandom(np.random.default_rng(1))
    for state in states:
        value = heuristic_rollout(domain, state, depth, fast)
        assert value == execute_plan(domain, domain.heuristic_plan(state, depth), state, slow)
    assert fast.standard_normal() == slow.standard_normal()


def test_fast_random_choice_index_and_skip_normals():
    rng, ref = FastRandom(np.random.default_rng(2)), FastRandom(np.random.default_rng(2))
    cumulative = np.cumsum([0.0, 1.0, 0.0, 2.5, 0.5, 0.0]).tolist()
    for _ in range(500):
        u = ref.random() * cumulative[-1]
        expected = next((i for i, c in enumerate(cumulative) if c > u), len(cumulative) - 1)
        assert rng.choice_index(cumulative) == expected
    for k in (0, 1, 7, 8191, 8192, 9000):  # across the 8192-draw block boundaries
        rng.skip_normals(k)
        for _ in range(k):
            ref.standard_normal()
        assert rng.standard_normal() == ref.standard_normal()
    assert rng.random() == ref.random()
