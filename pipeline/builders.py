"""Build domains, solvers and updaters from composed stage configs, validating everything up front.

``build_experiment(cfg)`` turns the ``domain``/``solver``/``updater`` nodes of a composed config into the
library's objects (frozen dataclasses and constructor calls, so every library-side check runs) and raises
``ConfigError`` naming the offending config field before any episode starts.
"""
from __future__ import annotations

import typing
from dataclasses import dataclass
from typing import Any, Callable

from omegaconf import DictConfig, OmegaConf

from pipeline.config_schema import UPDATERS
from pipeline.validate import ConfigError
from planning.core.pomdp import POMDP
from planning.domains import DOMAINS, make_domain
from planning.solvers.registry import SOLVERS, make_solver, solver_config


@dataclass(frozen=True)
class Experiment:
    """Everything an evaluate run needs, built and checked from one config.

    ``make_planner()`` / ``make_updater()`` build fresh objects, so no episode sees another's tree or state.
    """

    domain_name: str
    solver_name: str
    domain: POMDP
    solver_config: Any
    updater_config: Any
    make_planner: Callable[[], Any]
    make_updater: Callable[[], Any]


def _fields(node: DictConfig, group: str) -> tuple[str, dict[str, Any]]:
    if not isinstance(node, DictConfig) or "name" not in node:
        raise ConfigError(f"{group}: expected a {group} config group with a 'name' (choose {group}=<name>)")
    values = OmegaConf.to_container(node, resolve=True)
    name = values.pop("name")
    return name, values


def _domain_kwargs(domain_cls: type, values: dict[str, Any]) -> dict[str, Any]:
    """OmegaConf turns tuples into lists; give the constructor the tuples it declares."""
    hints = typing.get_type_hints(domain_cls.__init__)
    for key, value in values.items():
        if isinstance(value, list) and typing.get_origin(hints.get(key)) is tuple:
            values[key] = tuple(value)
    return values


def _strip_prefix(err: Exception, name: str) -> str:
    """The library's message without its own leading ``<name>: `` (the stage adds ``domain=<name>: ``)."""
    text = str(err)
    return text[len(name) + 2:] if text.startswith(f"{name}: ") else text


def check_budget(solver_name: str, values: dict[str, Any]) -> None:
    """``ConfigError`` for a ``solver.num_sims`` below 1 or a ``solver.max_seconds`` <= 0, whichever solver."""
    # The random baseline ignores num_sims, but a negative budget is a mistake whichever solver reads it.
    num_sims, max_seconds = values.get("num_sims"), values.get("max_seconds")
    if num_sims is not None and (isinstance(num_sims, bool) or num_sims < 1):
        raise ConfigError(f"solver.num_sims must be an integer >= 1 (or null), got {num_sims} (solver={solver_name})")
    if max_seconds is not None and not max_seconds > 0:
        raise ConfigError(f"solver.max_seconds must be > 0 (or null), got {max_seconds} (solver={solver_name})")


def build_experiment(cfg: DictConfig) -> Experiment:
    """Build and validate the domain, solver and updater of ``cfg``; raise ``ConfigError`` on any bad value."""
    domain_name, domain_values = _fields(cfg.domain, "domain")
    if domain_name not in DOMAINS:
        raise ConfigError(f"domain: unknown domain {domain_name!r}; valid domains: {', '.join(sorted(DOMAINS))}")
    try:
        domain = make_domain(domain_name, **_domain_kwargs(DOMAINS[domain_name], domain_values))
    except (ValueError, TypeError) as err:
        raise ConfigError(f"domain={domain_name}: {_strip_prefix(err, domain_name)}") from err

    solver_name, solver_values = _fields(cfg.solver, "solver")
    if solver_name not in SOLVERS:
        raise ConfigError(f"solver: unknown solver {solver_name!r}; valid solvers: {', '.join(sorted(SOLVERS))}")
    check_budget(solver_name, solver_values)
    try:
        solver_cfg = solver_config(solver_name, **solver_values)
        make_solver(solver_name, domain, **solver_values)  # solver/domain mismatches surface now, not mid-run
    except (ValueError, TypeError) as err:
        raise ConfigError(f"solver={solver_name}: {_strip_prefix(err, solver_name)}") from err

    updater_name, updater_values = _fields(cfg.updater, "updater")
    if updater_name not in UPDATERS:
        raise ConfigError(f"updater: unknown updater {updater_name!r}; valid updaters: {', '.join(sorted(UPDATERS))}")
    updater_cls, updater_config_cls = UPDATERS[updater_name]
    try:
        updater_cfg = updater_config_cls(**updater_values)
        updater_cls(domain, updater_cfg)
    except (ValueError, TypeError) as err:
        raise ConfigError(f"updater={updater_name}: {err}") from err

    return Experiment(
        domain_name=domain_name,
        solver_name=solver_name,
        domain=domain,
        solver_config=solver_cfg,
        updater_config=updater_cfg,
        make_planner=lambda: make_solver(solver_name, domain, **solver_values),
        make_updater=lambda: updater_cls(domain, updater_cfg),
    )
