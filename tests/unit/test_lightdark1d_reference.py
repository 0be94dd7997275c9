"""The LightDark1D reference study: its belief-space DP and the policy it gives (a coarse grid, for speed)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.studies.lightdark1d_reference import ReferencePolicy, interp, solve, stop_value
from planning.core.belief import ParticleBelief

COARSE = {"means": np.arange(-12.0, 16.0 + 1e-9, 0.25), "log_stds": np.linspace(math.log(0.01), math.log(5.0), 25)}


@pytest.fixture(scope="module")
def tables():
    return solve(0.9, **COARSE)


def test_the_value_is_the_best_of_stopping_and_moving_and_below_the_known_state_bound(tables):
    v, stop = tables["value"], tables["stop"]
    assert np.all(v >= stop - 1e-9)
    assert np.allclose(v, np.maximum(stop, np.maximum(tables["q_minus"], tables["q_plus"])), atol=1e-4)
    assert stop_value(0.0, 0.01) == pytest.approx(10.0)  # certain inside the goal
    b0 = float(interp(tables, "value", 2.0, math.log(3.0)))
    assert 0.0 < b0 < 7.55  # b0 is worth more than stopping blind (-5.8) and less than knowing y


def test_the_policy_stops_when_certain_in_the_goal_and_seeks_the_light_when_lost(tables):
    policy = ReferencePolicy(tables)
    rng = np.random.default_rng(0)
    certain = ParticleBelief([(0.1 + 0.01 * rng.standard_normal(), False) for _ in range(200)])
    assert policy.plan(certain, rng)[0] == (0,)
    lost = ParticleBelief([(2.0 + 3.0 * rng.standard_normal(), False) for _ in range(500)])
    assert policy.plan(lost, rng)[0] == (1,)  # towards the light at y = 5
    far = ParticleBelief([(4.0 + 0.01 * rng.standard_normal(), False) for _ in range(200)])
    assert policy.plan(far, rng)[0] == (-1,)  # localized at y = 4: walk back towards 0
