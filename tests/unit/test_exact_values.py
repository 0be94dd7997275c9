"""The tiger domains' exact values, checked three independent ways.

1. Closed forms: for the default tiger the optimal policy is "listen until one side leads by 2, then open",
   whose value solves a 2-state linear system by hand; for the default extended_tiger it is "listen 4
   times, open by the one reading".
2. Brute force: for short horizons, enumerate every observation history with plain Bayes updates.
3. Monte Carlo: the threshold policy played on the real domain classes scores its computed value, so the
   value iteration's model is the model the solvers see.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from planning.core.random_source import FastRandom
from planning.domains import ExtendedTiger, Tiger, make_domain
from planning.domains.exact import belief_grid_value, exact_value, lattice_value, threshold_policy_value


def tiger_margin_two_closed_form(accuracy: float, listen: float, gamma: float) -> float:
    """Infinite-horizon value at b0 of the margin-2 policy: V0 = l + g V1, V1 = l + g (P2 R2 + P0 V0)."""
    p_lead = accuracy**2 + (1 - accuracy) ** 2  # from a lead of 1, the next reading extends it
    expected_open = 10.0 * (accuracy**2 - (1 - accuracy) ** 2)  # = P2 * (10 * (2 p2 - 1))
    return (listen + gamma * listen + gamma**2 * expected_open) / (1 - gamma**2 * (1 - p_lead))


def extended_tiger_one_reading_closed_form(accuracy: float, listen: float, gamma: float, n: int) -> float:
    return listen * sum(gamma**i for i in range(n)) + gamma**n * 10.0 * (2 * accuracy - 1)


def brute_force_value(accuracy, listen, n, gamma, steps, p=0.5, counter=0) -> float:
    """Optimal value by recursion over every observation history (no grid, no count lattice)."""
    if steps == 0:
        return 0.0
    opened = max(p * -10 + (1 - p) * 10, p * 10 + (1 - p) * -10)
    if counter < n - 1:
        future = brute_force_value(accuracy, listen, n, gamma, steps - 1, p, counter + 1)
    else:
        future = 0.0
        for likelihood_left in (accuracy, 1 - accuracy):  # hearing "left", then hearing "right"
            prob = p * likelihood_left + (1 - p) * (1 - likelihood_left)
            if prob > 0:
                posterior = p * likelihood_left / prob
                future += prob * brute_force_value(accuracy, listen, n, gamma, steps - 1, posterior, 0)
    return max(opened, listen + gamma * future)


def play_threshold_policy(domain, margin: int, episodes: int, seed: int) -> np.ndarray:
    """Discounted returns of the margin policy on ``domain``'s own step()."""
    rng = FastRandom(np.random.default_rng(seed))
    returns = np.empty(episodes)
    for i in range(episodes):
        state, lead, total, discount = domain.sample_initial_state(rng), 0, 0.0, 1.0
        for _ in range(domain.info.max_steps):
            if abs(lead) >= margin:
                action = ("open_right",) if lead > 0 else ("open_left",)
            else:
                action = ("listen",)
            state, obs, reward, done = domain.step(state, action, rng)
            total += discount * reward
            discount *= domain.info.discount
            lead += (obs == "left") - (obs == "right")
            if done:
                break
        returns[i] = total
    return returns


def test_tiger_exact_value_is_the_margin_two_policy_value():
    expected = tiger_margin_two_closed_form(0.85, -1.0, 0.95)
    assert expected == pytest.approx(5.67309, abs=1e-5)
    # 50 steps truncate the infinite-horizon value by less than 1e-9 here.
    assert exact_value("tiger") == pytest.approx(expected, abs=1e-6)
    assert threshold_policy_value(Tiger(), 2) == pytest.approx(expected, abs=1e-6)


def test_extended_tiger_exact_value_is_the_one_reading_policy_value():
    expected = extended_tiger_one_reading_closed_form(0.85, -0.5, 0.95, 4)
    assert exact_value("extended_tiger") == pytest.approx(expected, abs=1e-6)
    assert exact_value("extended_tiger") < exact_value("tiger")  # silent listens make it harder


@pytest.mark.parametrize("steps", [1, 2, 3, 5, 8])
@pytest.mark.parametrize(
    "cls, kwargs",
    [
        (Tiger, {}),
        (Tiger, {"listen_accuracy": 0.7, "listen_reward": -0.3}),
        (ExtendedTiger, {}),
        (ExtendedTiger, {"listens_per_observation": 2, "listen_accuracy": 0.75, "listen_reward": -0.1}),
    ],
)
def test_grid_value_iteration_matches_brute_force_enumeration(cls, kwargs, steps):
    domain = cls(max_steps=steps, **kwargs)
    n = getattr(domain, "listens_per_observation", 1)
    expected = brute_force_value(domain.listen_accuracy, domain.listen_reward, n, domain.info.discount, steps)
    assert belief_grid_value(domain) == pytest.approx(expected, abs=1e-6)
    assert lattice_value(domain) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize(
    "cls, kwargs",
    [
        (Tiger, {}),
        (Tiger, {"listen_accuracy": 0.6, "listen_reward": -0.2}),
        (Tiger, {"listen_accuracy": 0.75, "listen_reward": -0.1, "max_steps": 20}),
        (ExtendedTiger, {}),
        (ExtendedTiger, {"listen_accuracy": 0.9, "listen_reward": -0.1, "discount": 0.99}),
    ],
)
def test_grid_value_iteration_matches_the_exact_count_lattice_and_bounds_threshold_policies(cls, kwargs):
    domain = cls(**kwargs)
    optimum = belief_grid_value(domain)
    assert optimum == pytest.approx(lattice_value(domain), abs=1e-4)
    for margin in range(6):
        assert threshold_policy_value(domain, margin) <= optimum + 1e-9


def test_a_one_step_horizon_opens_blind():
    assert exact_value("tiger", max_steps=1) == pytest.approx(0.0)  # opening blind (0) beats listening (-1)


@pytest.mark.parametrize("name, margin", [("tiger", 2), ("extended_tiger", 1), ("tiger", 3)])
def test_threshold_policy_value_matches_play_on_the_domain(name, margin):
    domain = make_domain(name)
    returns = play_threshold_policy(domain, margin, episodes=3000, seed=margin)
    stderr = returns.std(ddof=1) / math.sqrt(len(returns))
    assert abs(returns.mean() - threshold_policy_value(domain, margin)) < 4 * stderr


def test_exact_value_refuses_domains_without_one():
    with pytest.raises(ValueError, match="tiger, extended_tiger"):
        exact_value("lightdark1d")
