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


class ChainBonus:
    """Summaries are U values: 10 at the root, a fresh draw at each new child; R(b, b') = U(b) - U(b').
    ``expected`` must not be called under ``bonus_realized``."""

    def __init__(self) -> None:
        self.gen = np.random.default_rng(1)
        self.children: list[float] = []

    def root_belief(self, belief, rng):
        return 10.0

    def next_belief(self, b, action, obs, rng):
        self.children.append(float(self.gen.normal(5.0, 2.0)))
        return self.children[-1]

    def __call__(self, state, action, b, b_next):
        return b - b_next

    def expected(self, b, action, rng):
        raise AssertionError("the realized bonus needs no E_o estimate")


def test_the_realized_bonus_is_the_gain_to_the_child_reached_and_telescopes_along_the_path():
    """Issue 20, bonus farming: per simulation the bonus is U(b) - U(b_child) from the nodes' own summaries,
    so a path's bonuses sum to U(root) - U(leaf) whatever the intermediate estimates were."""
    bonus = ChainBonus()
    config = POMCPOWConfig(num_sims=50, max_depth=3, bonus_realized=True, rollout="random")
    search = POMCPOW(Idle(), config, belief_reward=bonus)
    _, info = search.plan(ParticleBelief([0]), np.random.default_rng(0))
    u1, u2, u3 = bonus.children[:3]  # Idle has one observation: the tree is one chain
    assert info["chosen_bonus"] == pytest.approx(10.0 - u1)
    gamma = Idle.info.discount
    one, two = 10.0 - u1, (10.0 - u1) + gamma * (u1 - u2)  # the first two simulations end at a new node
    three = two + gamma**2 * (u2 - u3)  # the other 48 reach depth 3
    assert info["q_values"][repr(("wait",))] == pytest.approx((one + two + 48 * three) / 50)
