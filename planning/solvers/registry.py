"""Solvers by name: each entry pairs a solver class with its frozen config dataclass."""
from __future__ import annotations

from dataclasses import fields
from typing import Any

from planning.core.pomdp import POMDP
from planning.solvers.active_learning import ActiveLearning, ActiveLearningConfig
from planning.solvers.entropy_regularized import EntropyRegularized, EntropyRegularizedConfig
from planning.solvers.pomcp import POMCP, POMCPConfig
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig
from planning.solvers.random_policy import RandomConfig, RandomPolicy
from planning.solvers.strug import STRUG, STRUGConfig

SOLVERS: dict[str, tuple[type, type]] = {
    "random": (RandomPolicy, RandomConfig),
    "pomcp": (POMCP, POMCPConfig),
    "pomcpow": (POMCPOW, POMCPOWConfig),
    "entropy_regularized": (EntropyRegularized, EntropyRegularizedConfig),
    "active_learning": (ActiveLearning, ActiveLearningConfig),
    "strug": (STRUG, STRUGConfig),
}


def solver_config(name: str, **overrides: Any):
    """The config dataclass of solver ``name`` with ``overrides``; unknown names and fields fail clearly."""
    if name not in SOLVERS:
        raise ValueError(f"unknown solver {name!r}; valid solvers: {', '.join(sorted(SOLVERS))}")
    config_cls = SOLVERS[name][1]
    valid = {f.name for f in fields(config_cls)}
    unknown = sorted(set(overrides) - valid)
    if unknown:
        raise ValueError(f"solver {name!r} has no field(s) {unknown}; valid fields: {sorted(valid)}")
    return config_cls(**overrides)


def make_solver(name: str, domain: POMDP, **overrides: Any):
    """Build solver ``name`` for ``domain`` with config ``overrides``."""
    config = solver_config(name, **overrides)
    return SOLVERS[name][0](domain, config)
