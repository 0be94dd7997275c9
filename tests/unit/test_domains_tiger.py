"""Step semantics and observation likelihoods of tiger and extended_tiger."""
from __future__ import annotations

import math

import numpy as np
import pytest

from planning.core.random_source import FastRandom
from planning.domains import ExtendedTiger, Tiger
from planning.domains.tiger import LEFT, RIGHT, TERMINAL


def rng(seed: int = 0) -> FastRandom:
    return FastRandom(np.random.default_rng(seed))


def test_tiger_rewards_and_termination():
    tiger, r = Tiger(), rng()
    listened = tiger.step(LEFT, ("listen",), r)
    assert listened.next_state == LEFT and listened.reward == -1.0 and not listened.done
    assert listened.observation in ("left", "right")
    assert tiger.step(LEFT, ("open_left",), r) == (TERMINAL, "none", -10.0, True)
    assert tiger.step(LEFT, ("open_right",), r) == (TERMINAL, "none", 10.0, True)
    assert tiger.step(RIGHT, ("open_right",), r) == (TERMINAL, "none", -10.0, True)
    assert tiger.step(RIGHT, ("open_left",), r) == (TERMINAL, "none", 10.0, True)
    assert tiger.is_terminal(TERMINAL) and not tiger.is_terminal(LEFT)
    assert tiger.info.discount == 0.95 and tiger.info.max_steps == 50 and tiger.info.reward_range == (-10.0, 10.0)


def test_tiger_initial_side_is_uniform():
    tiger, r = Tiger(), rng(1)
    lefts = sum(tiger.sample_initial_state(r) == LEFT for _ in range(4000))
    assert abs(lefts / 4000 - 0.5) < 4 * math.sqrt(0.25 / 4000)


@pytest.mark.parametrize("accuracy", [0.85, 0.6])
@pytest.mark.parametrize("side", [LEFT, RIGHT])
def test_tiger_listen_frequency_matches_obs_log_likelihood(accuracy, side):
    tiger, r, n = Tiger(listen_accuracy=accuracy), rng(2), 6000
    heard = [tiger.step(side, ("listen",), r).observation for _ in range(n)]
    for obs in ("left", "right"):
        expected = math.exp(tiger.obs_log_likelihood(obs, side, ("listen",)))
        assert abs(heard.count(obs) / n - expected) < 4 * math.sqrt(expected * (1 - expected) / n)
    assert math.exp(tiger.obs_log_likelihood("left" if side == LEFT else "right", side, ("listen",))) == pytest.approx(
        accuracy
    )


def test_tiger_impossible_observations_have_zero_likelihood():
    tiger = Tiger()
    assert tiger.obs_log_likelihood("none", LEFT, ("listen",)) == -math.inf
    assert tiger.obs_log_likelihood("left", TERMINAL, ("open_left",)) == -math.inf
    assert tiger.obs_log_likelihood("none", TERMINAL, ("open_right",)) == 0.0
    assert tiger.obs_log_likelihood("up", LEFT, ("listen",)) == -math.inf


def test_tiger_opening_draws_no_random_numbers():
    tiger = Tiger()
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    tiger.step(LEFT, ("open_left",), a)
    assert a.random() == b.random()


def test_tiger_heuristic_plan_opens_the_safe_door():
    tiger = Tiger()
    assert tiger.heuristic_plan(LEFT, 50) == [("open_right",)]
    assert tiger.heuristic_plan(RIGHT, 50) == [("open_left",)]
    assert tiger.heuristic_plan(TERMINAL, 50) == []


def test_extended_tiger_hears_only_every_fourth_consecutive_listen():
    domain, r = ExtendedTiger(), rng(3)
    state = (RIGHT, 0, False)
    for episode_listen in range(1, 13):
        result = domain.step(state, ("listen",), r)
        assert result.reward == -0.5 and not result.done
        if episode_listen % 4 == 0:
            assert result.observation in ("left", "right") and result.next_state == (RIGHT, 0, False)
        else:
            assert result.observation == "none" and result.next_state == (RIGHT, episode_listen % 4, False)
        state = result.next_state


def test_extended_tiger_opening_ends_the_episode_and_resets_the_counter():
    domain, r = ExtendedTiger(), rng(4)
    assert domain.step((LEFT, 2, False), ("open_left",), r) == ((LEFT, 0, True), "none", -10.0, True)
    assert domain.step((LEFT, 3, False), ("open_right",), r) == ((LEFT, 0, True), "none", 10.0, True)
    assert domain.is_terminal((LEFT, 0, True))
    assert domain.sample_initial_state(r)[1:] == (0, False)
    assert domain.info.reward_range == (-10.0, 10.0)


def test_extended_tiger_obs_log_likelihood_matches_sampling():
    domain, r, n = ExtendedTiger(), rng(5), 6000
    listen = ("listen",)
    silent = domain.step((LEFT, 1, False), listen, r)
    assert domain.obs_log_likelihood("none", silent.next_state, listen) == 0.0
    assert domain.obs_log_likelihood("left", silent.next_state, listen) == -math.inf
    heard = [domain.step((LEFT, 3, False), listen, r).observation for _ in range(n)]
    expected = math.exp(domain.obs_log_likelihood("left", (LEFT, 0, False), listen))
    assert expected == pytest.approx(0.85)
    assert abs(heard.count("left") / n - expected) < 4 * math.sqrt(expected * (1 - expected) / n)
    assert domain.obs_log_likelihood("none", (LEFT, 0, False), listen) == -math.inf
    assert domain.obs_log_likelihood("none", (LEFT, 0, True), ("open_left",)) == 0.0


def test_extended_tiger_with_one_listen_per_observation_behaves_like_tiger():
    domain, tiger = ExtendedTiger(listens_per_observation=1, listen_reward=-1.0), Tiger()
    a, b = rng(6), rng(6)
    for _ in range(200):
        ours, theirs = domain.step((LEFT, 0, False), ("listen",), a), tiger.step(LEFT, ("listen",), b)
        assert (ours.observation, ours.reward) == (theirs.observation, theirs.reward)


def test_extended_tiger_rejects_a_malformed_state():
    with pytest.raises(ValueError, match="not a state"):
        ExtendedTiger().step((LEFT, 7, False), ("listen",), rng())
