"""Same seed and config give identical numbers for every domain x solver pair in the registries."""
from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import pipeline.evaluate as evaluate
from planning.core.simulate import episode_streams
from planning.domains import DOMAINS
from planning.solvers.registry import SOLVERS

REPO = Path(__file__).resolve().parents[2]
TINY = ("episodes=2", "solver.num_sims=30", "updater.n_particles=100", "domain.max_steps=4", "progress=false")
PAIRS = [pytest.param(d, s, marks=() if d == "tiger" else pytest.mark.slow)
         for d in sorted(DOMAINS) for s in sorted(SOLVERS)]
"""Every pair; the tiger row stays in the fast lane (``-m "not slow"``), the rest run with the slow tests."""


def compose_evaluate(*overrides: str):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose("evaluate", overrides=[*TINY, *overrides])


def numbers(results: dict) -> tuple:
    """Everything seeded (timings excluded)."""
    return tuple(results[k] for k in ("returns", "undiscounted_returns", "steps", "simulations", "depletions"))


@pytest.mark.parametrize("domain,solver", PAIRS)
def test_same_seed_same_numbers(domain, solver):
    cfg = compose_evaluate(f"domain={domain}", f"solver={solver}", "seed=11")
    assert numbers(evaluate.run(cfg)) == numbers(evaluate.run(cfg))


def test_episode_does_not_depend_on_other_episodes():
    one = evaluate.run(compose_evaluate("domain=lightdark1d", "solver=pomcp", "episodes=1", "seed=5"))
    two = evaluate.run(compose_evaluate("domain=lightdark1d", "solver=pomcp", "episodes=2", "seed=5"))
    assert two["returns"][:1] == one["returns"]


def test_streams_are_independent_and_seeded():
    a, b = episode_streams(0, 0), episode_streams(0, 0)
    draws = {name: rng.random(4).tolist() for name, rng in a.items()}
    assert draws == {name: rng.random(4).tolist() for name, rng in b.items()}
    assert len({tuple(v) for v in draws.values()}) == len(draws)
    assert episode_streams(0, 1)["world"].random() != episode_streams(0, 0)["world"].random()
