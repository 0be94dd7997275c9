"""The particle-filter updater: rejection, likelihood weighting, ESS resampling and counted reinvigoration."""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.core.simulate import run_episode
from planning.core.updater import ParticleFilter, ParticleFilterConfig
from planning.domains import make_domain
from planning.domains.tiger import LEFT, RIGHT


def test_rejection_update_matches_bayes_on_tiger():
    tiger = make_domain("tiger")
    belief = ParticleBelief([LEFT, RIGHT] * 2000)
    updated, info = ParticleFilter(tiger, ParticleFilterConfig(n_particles=4000)).update(
        belief, ("listen",), "left", np.random.default_rng(0))
    p_left = np.mean([s == LEFT for s in updated.particles])
    assert not info.depleted and len(updated) == 4000
    assert p_left == pytest.approx(0.85, abs=0.02)  # Bayes: 0.85 * 0.5 / 0.5


def test_impossible_observation_is_a_counted_depletion_not_a_crash():
    tiger = make_domain("tiger")
    belief = ParticleBelief([LEFT] * 10)
    # After opening a door the only observation is "none": "left" cannot be explained by any particle.
    updated, info = ParticleFilter(tiger, ParticleFilterConfig(n_particles=10)).update(
        belief, ("open_left",), "left", np.random.default_rng(0))
    assert info.depleted and len(updated) == 10


def test_likelihood_weighting_concentrates_on_the_observation():
    domain = make_domain("lightdark1d")
    rng = np.random.default_rng(1)
    belief = ParticleBelief([(y, False) for y in rng.normal(2.0, 3.0, 2000)])
    updated, info = ParticleFilter(domain, ParticleFilterConfig(n_particles=2000)).update(
        belief, (1,), 5.0, rng)  # at y = 5 the observation noise is 0.01
    mean = np.average([s[0] for s in updated.particles], weights=updated.weights)
    assert not info.depleted and abs(mean - 5.0) < 0.5  # prior mean 3.0 after the move; light at 5
    assert info.effective_sample_size < 500  # a sharp observation keeps few of the 2000 particles


def test_low_ess_belief_is_resampled_before_weighting():
    domain = make_domain("lightdark1d")
    weights = np.full(100, 1e-6)
    weights[0] = 1.0
    belief = ParticleBelief([(float(i), False) for i in range(100)], weights)
    assert belief.effective_sample_size() < 50
    updated, _ = ParticleFilter(domain, ParticleFilterConfig(n_particles=100)).update(
        belief, (1,), 1.0, np.random.default_rng(2))
    assert len(updated) == 100
    assert np.mean([abs(s[0] - 1.0) < 1e-6 for s in updated.particles]) > 0.9  # mostly copies of particle 0


def test_unexplainable_observation_reinvigorates_from_the_domain():
    domain = make_domain("lightdark2d")
    belief = ParticleBelief([(10.0, 5.0, False)] * 50)  # every particle pressed against the right wall...
    updated, info = ParticleFilter(domain, ParticleFilterConfig(n_particles=50)).update(
        belief, ("right", 0.5), "none", np.random.default_rng(3))  # ...yet the wall was not seen
    assert info.depleted and len(updated) == 50
    assert all(s[0] < 9.95 for s in updated.particles)  # the domain's proposal: off the wall


class PushRight:
    """A fixed policy: a short step right, whatever the belief."""

    def plan(self, belief, rng):
        return ("right", 0.5), {}


def test_episodes_report_depletions():
    domain = make_domain("lightdark2d")
    belief = ParticleBelief([(10.0, 5.0, False)] * 20)  # a confidently wrong prior: the agent starts near x = 2
    result = run_episode(domain, PushRight(), ParticleFilter(domain, ParticleFilterConfig(20)),
                         belief, np.random.default_rng(5), np.random.default_rng(4), max_steps=3)
    assert result.depletions >= 1


@pytest.mark.parametrize("field,value", [("n_particles", 0), ("resample_ess_fraction", 1.5), ("max_tries_factor", 0)])
def test_bad_updater_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ParticleFilterConfig(**{field: value})


def test_reinvigorated_particles_are_not_weighted_by_the_observation_twice():
    """Issue 20, item 6: the domain's reinvigoration draws already follow the reading (an approximate
    posterior given obs alone), so the filter keeps them equally weighted, with the proposal's spread
    (weighting by Z again would shrink the x spread from ~0.015 to ~0.011 at this reading)."""
    domain = make_domain("lightdark2d")
    belief = ParticleBelief([(2.0, 5.0, False)] * 100)  # far from the wall that the reading comes from
    obs = ("x", 10.03)
    updated, info = ParticleFilter(domain, ParticleFilterConfig(n_particles=4000)).update(
        belief, ("right", 1.0), obs, np.random.default_rng(6))
    assert info.depleted and len(updated) == 4000
    assert np.allclose(updated.weights, updated.weights[0])
    xs = np.array([s[0] for s in updated.particles])
    proposal = np.array([s[0] for s in domain.reinvigorate(("right", 1.0), obs, 4000, np.random.default_rng(7))])
    assert np.std(xs) == pytest.approx(np.std(proposal), rel=0.08)
