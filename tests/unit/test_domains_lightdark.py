"""Step semantics, observation likelihoods and reinvigoration of lightdark1d and lightdark2d."""
from __future__ import annotations

import math

import numpy as np
import pytest

from planning.core.random_source import FastRandom
from planning.domains import LightDark1D, LightDark2D


def rng(seed: int = 0) -> FastRandom:
    return FastRandom(np.random.default_rng(seed))


def gaussian_log_density(x: float, mean: float, std: float) -> float:
    return -0.5 * ((x - mean) / std) ** 2 - math.log(std * math.sqrt(2.0 * math.pi))


def assert_standard_normal(z: np.ndarray) -> None:
    n = len(z)
    assert abs(z.mean()) < 4 / math.sqrt(n)
    assert abs(z.var() - 1.0) < 4 * math.sqrt(2.0 / n)


# ---------------------------------------------------------------- lightdark1d


def test_lightdark1d_moves_are_exact_and_free():
    domain, r = LightDark1D(), rng()
    for y, move in ((2.0, 1), (2.0, -1), (-7.5, 1)):
        result = domain.step((y, False), (move,), r)
        assert result.next_state == (y + move, False) and result.reward == 0.0 and not result.done


@pytest.mark.parametrize(
    "y, reward", [(0.0, 10.0), (0.99, 10.0), (-0.99, 10.0), (1.0, -10.0), (-1.5, -10.0), (5.0, -10.0)]
)
def test_lightdark1d_stop_ends_the_episode_with_the_goal_reward(y, reward):
    domain = LightDark1D()
    result = domain.step((y, False), (0,), rng())
    assert result.next_state == (y, True) and result.reward == reward and result.done
    assert domain.is_terminal(result.next_state)


def test_lightdark1d_initial_state_is_normal_2_3():
    domain, r = LightDark1D(), rng(1)
    ys = np.array([domain.sample_initial_state(r)[0] for _ in range(4000)])
    assert_standard_normal((ys - 2.0) / 3.0)
    assert domain.info.discount == 0.9 and domain.info.max_steps == 100


@pytest.mark.parametrize("y", [5.0, 4.0, 0.0, -3.0])
def test_lightdark1d_observation_noise_matches_obs_log_likelihood(y):
    domain, r = LightDark1D(), rng(2)
    std = abs(y - 1.0 - 5.0) / math.sqrt(2.0) + 0.01  # observed at the next state, y - 1
    results = [domain.step((y, False), (-1,), r) for _ in range(3000)]
    obs = np.array([res.observation for res in results])
    assert_standard_normal((obs - (y - 1.0)) / std)
    for res in results[:20]:
        expected = gaussian_log_density(res.observation, y - 1.0, std)
        assert domain.obs_log_likelihood(res.observation, res.next_state, (-1,)) == pytest.approx(expected)


def test_lightdark1d_light_is_sharp_and_dark_is_blurred():
    domain = LightDark1D()
    # The same 0.5 error is very unlikely at the light and barely matters in the dark.
    assert domain.obs_log_likelihood(5.5, (5.0, False), (1,)) < -1000
    assert domain.obs_log_likelihood(-9.5, (-10.0, False), (1,)) > -3.5


def test_lightdark1d_reinvigorate_gives_states_near_the_observation():
    domain = LightDark1D()
    states = domain.reinvigorate((1,), 4.9, 200, rng(3))
    assert len(states) == 200 and all(not done for _, done in states)
    ys = np.array([y for y, _ in states])
    assert abs(ys.mean() - 4.9) < 0.05
    assert all(domain.obs_log_likelihood(4.9, s, (1,)) > -math.inf for s in states)
    assert all(done for _, done in domain.reinvigorate((0,), 1.0, 5, rng(3)))


@pytest.mark.parametrize("y", [0.3, -0.7, 2.0, 3.6, -4.2, 12.01])
def test_lightdark1d_heuristic_plan_stops_in_the_middle_of_the_goal(y):
    domain, r = LightDark1D(), rng(4)
    plan = domain.heuristic_plan((y, False), 100)
    assert plan[-1] == (0,) and len(plan) == math.floor(abs(y) + 0.5) + 1
    state, reward = (y, False), None
    for action in plan[:-1]:
        state, _, reward, _ = domain.step(state, action, r)
    assert abs(state[0]) <= 0.5  # robust: the same plan succeeds from any state within 0.5 of this one
    state, _, reward, _ = domain.step(state, plan[-1], r)
    assert reward == 10.0 and domain.is_terminal(state)


def test_lightdark1d_heuristic_plan_does_not_stop_when_the_goal_is_out_of_reach():
    plan = LightDark1D().heuristic_plan((30.5, False), 10)
    assert plan == [(-1,)] * 10


# ---------------------------------------------------------------- lightdark2d


def test_lightdark2d_moves_are_exact_plus_small_noise_and_free():
    domain, r = LightDark2D(), rng(5)
    for direction, (dx, dy) in {"left": (-0.4, 0), "right": (0.4, 0), "up": (0, 0.4), "down": (0, -0.4)}.items():
        results = [domain.step((5.0, 5.0, False), (direction, 0.4), r) for _ in range(2000)]
        assert all(res.reward == 0.0 and not res.done for res in results)
        xs = np.array([res.next_state[0] for res in results])
        ys = np.array([res.next_state[1] for res in results])
        assert_standard_normal((xs - 5.0 - dx) / 0.05)
        assert_standard_normal((ys - 5.0 - dy) / 0.05)


def test_lightdark2d_moves_clip_to_the_box():
    domain, r = LightDark2D(), rng(6)
    for _ in range(200):
        x, y, _ = domain.step((9.9, 0.1, False), ("right", 1.0), r).next_state
        assert x == 10.0 and 0.0 <= y <= 10.0
        x, y, _ = domain.step((0.2, 9.8, False), ("up", 1.0), r).next_state
        assert y == 10.0 and 0.0 <= x <= 10.0


@pytest.mark.parametrize(
    "x, reward", [(2.5, 10.0), (3.0, 10.0), (3.5, 10.0), (2.49, -10.0), (3.51, -10.0), (9.0, -10.0)]
)
def test_lightdark2d_stop_rewards_the_goal_band_whatever_y(x, reward):
    domain = LightDark2D()
    for y in (0.0, 5.0, 10.0):
        result = domain.step((x, y, False), ("stop",), rng())
        assert result.next_state == (x, y, True) and result.reward == reward and result.done


def test_lightdark2d_initial_state_distribution():
    domain, r = LightDark2D(), rng(7)
    states = np.array([domain.sample_initial_state(r)[:2] for _ in range(4000)])
    assert states.min() >= 0.0 and states.max() <= 10.0
    # Clipping at 0 touches x only beyond 1.3 sigma; compare the medians, which clipping leaves alone.
    assert abs(np.median(states[:, 0]) - 2.0) < 0.1 and abs(np.median(states[:, 1]) - 5.0) < 0.1
    assert domain.info.discount == 0.95 and domain.info.max_steps == 40


@pytest.mark.parametrize(
    "position, kind", [((5.0, 5.0), "none"), ((10.0, 5.0), "x"), ((5.0, 10.0), "y"), ((10.0, 10.0), "xy")]
)
def test_lightdark2d_walls_decide_what_is_observed(position, kind):
    domain, r = LightDark2D(motion_noise_std=0.0), rng(8)
    state = (position[0] - 0.3, position[1], False) if position[0] == 10.0 else (position[0], position[1], False)
    result = domain.step(state, ("right", 0.3) if position[0] == 10.0 else ("left", 0.0), r)
    obs = result.observation
    assert (obs if obs == "none" else obs[0]) == kind
    assert math.isfinite(domain.obs_log_likelihood(obs, result.next_state, ("right", 0.3)))
    for other in ("none", ("x", 10.0), ("y", 10.0), ("xy", 10.0, 10.0)):
        if (other if other == "none" else other[0]) != kind:
            assert domain.obs_log_likelihood(other, result.next_state, ("left", 0.0)) == -math.inf


def test_lightdark2d_wall_readings_match_obs_log_likelihood():
    domain, r = LightDark2D(motion_noise_std=0.0), rng(9)  # stay in the corner
    corner = (10.0, 10.0, False)
    results = [domain.step(corner, ("right", 1.0), r) for _ in range(3000)]
    readings = np.array(
        [[res.observation[1] - res.next_state[0], res.observation[2] - res.next_state[1]] for res in results]
    )
    assert_standard_normal(readings[:, 0] / 0.05)
    assert_standard_normal(readings[:, 1] / 0.05)
    for res in results[:20]:
        (x, y, _), (_, ox, oy) = res.next_state, res.observation
        expected = gaussian_log_density(ox, x, 0.05) + gaussian_log_density(oy, y, 0.05)
        assert domain.obs_log_likelihood(res.observation, res.next_state, ("right", 1.0)) == pytest.approx(expected)
    assert domain.obs_log_likelihood(("x", 9.97), (9.96, 3.0, False), ("up", 0.1)) == pytest.approx(
        gaussian_log_density(9.97, 9.96, 0.05)
    )


@pytest.mark.parametrize("obs", ["none", ("x", 9.98), ("y", 10.01), ("xy", 9.99, 9.97)])
def test_lightdark2d_reinvigorate_gives_states_consistent_with_the_observation(obs):
    domain = LightDark2D()
    states = domain.reinvigorate(("up", 0.5), obs, 100, rng(10))
    assert len(states) == 100
    for state in states:
        assert 0.0 <= state[0] <= 10.0 and 0.0 <= state[1] <= 10.0 and not state[2]
        assert domain.obs_log_likelihood(obs, state, ("up", 0.5)) > -math.inf


@pytest.mark.parametrize("x", [0.0, 0.4, 2.0, 3.2, 6.6, 10.0])
def test_lightdark2d_heuristic_plan_reaches_the_band_centre(x):
    domain, r = LightDark2D(motion_noise_std=0.0), rng(11)
    plan = domain.heuristic_plan((x, 7.0, False), 40)
    assert plan[-1] == ("stop",)
    assert all(action[0] in ("left", "right") for action in plan[:-1])
    state, reward = (x, 7.0, False), None
    for action in plan:
        state, _, reward, _ = domain.step(state, action, r)
    assert reward == 10.0
    if not 2.5 <= x <= 3.5:
        assert state[0] == pytest.approx(3.0) and len(plan) == math.ceil(abs(x - 3.0)) + 1
    else:
        assert plan == [("stop",)]
