"""A belief-dependent bonus re-estimated as its node is revisited (issue 20, item 6: ``bonus_refresh``)."""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig
from tests.unit.search_toys import Idle


class NoisyBonus:
    """A belief-dependent reward whose every estimate is a fresh draw 1 + N(0, 1); it records the draws."""

    def __init__(self) -> None:
        self.root_draws: list[float] = []
        self.gen = np.random.default_rng(0)

    def root_belief(self, belief, rng):
        return "root"

    def next_belief(self, b, action, obs, rng):
        return "child"

    def expected(self, b, action, rng):
        draw = 1.0 + float(self.gen.standard_normal())
        if b == "root":
            self.root_draws.append(draw)
        return draw


@pytest.mark.parametrize("refresh", [False, True])
def test_the_bonus_is_the_mean_of_draws_at_visits_1_2_4_8_when_refreshed(refresh):
    bonus = NoisyBonus()
    search = POMCPOW(Idle(), POMCPOWConfig(num_sims=100, max_depth=2, bonus_refresh=refresh), belief_reward=bonus)
    _, info = search.plan(ParticleBelief([0]), np.random.default_rng(0))
    # visits 0, 1, 2, 4, 8, 16, 32, 64 of the root action: 8 estimates, or the first one only
    assert len(bonus.root_draws) == (8 if refresh else 1)
    assert info["chosen_bonus"] == pytest.approx(float(np.mean(bonus.root_draws)))
