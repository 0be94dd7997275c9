"""Checks every toy domain shares: registry, task sheets, interface, determinism, bad input."""
from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from planning.core.pomdp import POMDP, StepResult
from planning.core.random_source import FastRandom
from planning.domains import DOMAINS, make_domain

NAMES = sorted(DOMAINS)


def random_episode(domain, seed: int, buffered: bool) -> list:
    """(state, action, obs, reward, done) for one episode under the uniform random policy."""
    generator = np.random.default_rng(seed)
    rng = FastRandom(generator) if buffered else generator
    state = domain.sample_initial_state(rng)
    trajectory = []
    for _ in range(domain.info.max_steps):
        action = domain.action_schema.sample(rng)
        result = domain.step(state, action, rng)
        trajectory.append((state, action, result.observation, result.reward, result.done))
        state = result.next_state
        if result.done:
            break
    return trajectory


def test_registry_names_the_four_toy_domains():
    assert set(DOMAINS) == {"tiger", "extended_tiger", "lightdark1d", "lightdark2d"}


def test_unknown_domain_name_lists_the_valid_names():
    with pytest.raises(ValueError) as err:
        make_domain("tigger")
    message = str(err.value)
    assert "tigger" in message
    for name in NAMES:
        assert name in message


@pytest.mark.parametrize("name", NAMES)
def test_module_opens_with_a_task_sheet(name):
    module = importlib.import_module(DOMAINS[name].__module__)
    sheet = (module.__doc__ or "").lower()
    assert "task sheet" in sheet
    for heading in ("state:", "actions:", "observations:", "reward:", "termination:", "randomization:", "success:"):
        assert heading in sheet, f"{name}: task sheet lacks {heading!r}"


@pytest.mark.parametrize("name", NAMES)
def test_domain_satisfies_the_protocol_and_declares_its_info(name):
    domain = make_domain(name)
    assert isinstance(domain, POMDP)
    assert domain.info.name == name
    assert callable(domain.obs_log_likelihood)
    assert domain.info.continuous_observations == name.startswith("lightdark")


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("buffered", [False, True])
def test_same_seed_gives_the_same_trajectory(name, buffered):
    domain = make_domain(name)
    first = [random_episode(domain, seed, buffered) for seed in range(5)]
    second = [random_episode(make_domain(name), seed, buffered) for seed in range(5)]
    assert first == second
    assert first != [random_episode(domain, seed + 100, buffered) for seed in range(5)]


@pytest.mark.parametrize("name", NAMES)
def test_random_play_respects_reward_range_terminal_and_observation_model(name):
    domain = make_domain(name)
    lo, hi = domain.info.reward_range
    rng = FastRandom(np.random.default_rng(3))
    for _ in range(50):
        state = domain.sample_initial_state(rng)
        assert not domain.is_terminal(state)
        for _ in range(domain.info.max_steps):
            action = domain.action_schema.sample(rng)
            domain.action_schema.validate(action)
            result = domain.step(state, action, rng)
            assert isinstance(result, StepResult)
            hash(result.next_state), hash(result.observation)
            assert lo <= result.reward <= hi
            assert domain.is_terminal(result.next_state) == result.done
            # The observation a step emits is always possible under the domain's own likelihood.
            assert domain.obs_log_likelihood(result.observation, result.next_state, action) > -math.inf
            state = result.next_state
            if result.done:
                break
        if domain.is_terminal(state):
            again = domain.step(state, domain.action_schema.sample(rng), rng)
            assert again.done and again.reward == 0.0 and domain.is_terminal(again.next_state)


@pytest.mark.parametrize("name", NAMES)
def test_heuristic_plan_fits_the_schema_and_ends_with_the_terminal_action(name):
    domain = make_domain(name)
    rng = np.random.default_rng(5)
    for _ in range(20):
        state = domain.sample_initial_state(rng)
        plan = domain.heuristic_plan(state, domain.info.max_steps)
        assert 1 <= len(plan) <= domain.info.max_steps
        for action in plan:
            domain.action_schema.validate(action)
        assert domain.heuristic_plan(state, 0) == []


@pytest.mark.parametrize(
    "name, kwargs, field",
    [
        ("tiger", {"discount": 1.5}, "discount"),
        ("tiger", {"discount": 0.0}, "discount"),
        ("tiger", {"max_steps": 0}, "max_steps"),
        ("tiger", {"listen_accuracy": 1.2}, "listen_accuracy"),
        ("tiger", {"listen_reward": 1.0}, "listen_reward"),
        ("extended_tiger", {"listens_per_observation": 0}, "listens_per_observation"),
        ("extended_tiger", {"max_steps": 2.5}, "max_steps"),
        ("extended_tiger", {"listen_accuracy": 0.3}, "listen_accuracy"),
        ("lightdark1d", {"initial_std": -1.0}, "initial_std"),
        ("lightdark1d", {"discount": -0.1}, "discount"),
        ("lightdark1d", {"initial_mean": float("nan")}, "initial_mean"),
        ("lightdark2d", {"observation_noise_std": 0.0}, "observation_noise_std"),
        ("lightdark2d", {"motion_noise_std": -0.05}, "motion_noise_std"),
        ("lightdark2d", {"initial_mean": (1.0,)}, "initial_mean"),
        ("lightdark2d", {"max_steps": -3}, "max_steps"),
    ],
)
def test_bad_constructor_input_fails_naming_the_field(name, kwargs, field):
    with pytest.raises(ValueError, match=field):
        make_domain(name, **kwargs)


@pytest.mark.parametrize(
    "name, action",
    [("tiger", ("jump",)), ("extended_tiger", ("jump",)), ("lightdark1d", (2,)), ("lightdark2d", ("fly", 0.5))],
)
def test_unknown_action_fails_naming_the_action(name, action):
    domain = make_domain(name)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="action"):
        domain.step(domain.sample_initial_state(rng), action, rng)
