"""Non-clairvoyant leaves (issue 20, item 1): the belief_heuristic rollout plans for a guess drawn from the
leaf's belief, so a leaf whose belief is uncertain is worth less than one where the state is known."""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.random_source import FastRandom
from planning.domains import make_domain
from planning.solvers.common import heuristic_rollout
from planning.solvers.leaf_belief import LeafBelief, belief_heuristic_rollout, next_leaf_belief, root_leaf_belief
from planning.solvers.registry import make_solver


def test_an_uncertain_leaf_is_worth_less_than_the_value_of_knowing_the_state():
    domain = make_domain("lightdark1d")
    rng = FastRandom.wrap(np.random.default_rng(0))
    leaf = LeafBelief(((-3.0, False), (3.0, False)), [1.0, 2.0])  # two equally likely places
    known = heuristic_rollout(domain, (3.0, False), 20, rng)
    guessed = np.mean([belief_heuristic_rollout(domain, (3.0, False), leaf, 20, rng) for _ in range(400)])
    assert known == pytest.approx(10 * 0.9 ** 3)
    assert abs(guessed) < 1.5  # half the guesses walk the wrong way: about (+7.29 - 7.29) / 2


def test_a_leaf_whose_particles_agree_on_the_plan_is_as_good_as_knowing_the_state():
    domain = make_domain("lightdark1d")
    rng = FastRandom.wrap(np.random.default_rng(1))
    root = root_leaf_belief(ParticleBelief([(y, False) for y in np.linspace(3.5, 4.5, 200)]), 20, rng)
    own = (5.2, False)  # after moving right; every particle's plan (5 or 6 moves left, stop) works from here
    leaf = next_leaf_belief(domain, root, (1,), 5.2, own, 20, rng, domain.obs_log_likelihood)
    values = [belief_heuristic_rollout(domain, own, leaf, 20, rng) for _ in range(50)]
    assert np.mean(values) == pytest.approx(heuristic_rollout(domain, own, 20, rng), abs=1e-9)


def test_discrete_observations_keep_only_the_particles_that_produce_them():
    domain = make_domain("lightdark2d")
    rng = FastRandom.wrap(np.random.default_rng(2))
    root = LeafBelief(((2.0, 5.0, False), (9.8, 5.0, False)), [1.0, 2.0])
    leaf = next_leaf_belief(domain, root, ("right", 0.5), "none", (2.5, 5.0, False), 30, rng,
                            domain.obs_log_likelihood)
    assert all(s[0] < 9.95 for s in leaf.states)  # the particle pushed onto the wall would have seen it


@pytest.mark.parametrize("solver", ["pomcpow", "strug"])
def test_belief_heuristic_rollout_is_a_solver_option(solver):
    domain = make_domain("lightdark1d")
    belief = ParticleBelief([(y, False) for y in np.random.default_rng(3).normal(2.0, 3.0, 200)], steps_left=20)
    action, info = make_solver(solver, domain, num_sims=100, rollout="belief_heuristic").plan(
        belief, np.random.default_rng(4))
    assert action in {(-1,), (0,), (1,)} and info["simulations"] == 100
    with pytest.raises(ValueError, match="rollout"):
        make_solver("pomcp", domain, rollout="belief_heuristic")
