"""Structured-config schemas (ConfigStore) for the stage configs, derived from the library's own defaults.

Defaults live in exactly one place: a solver's schema is generated (``pipeline.schemas.schema_of``) from the
frozen config dataclass in ``planning.solvers.registry.SOLVERS`` (plus a ``name`` field saying which solver
it is), a domain's from
its constructor's keyword arguments, the updater's from ``ParticleFilterConfig``. A solver added to the
registry gets a schema here automatically; it only needs a two-line ``conf/solver/<name>.yaml`` (a test
checks that every registry entry has one and that it composes).

The generated schemas are plain (not frozen) dataclasses: OmegaConf makes a frozen dataclass read-only,
which would refuse command-line overrides. Immutability is restored where it matters, when the stage
builds the library's frozen dataclasses from the composed config (``pipeline.builders``).

Stored as ``schema/domain/<name>``, ``schema/solver/<name>``, ``schema/updater/<name>`` and
``evaluate_schema``; each group file pulls its schema in with ``- /schema/<group>/<name>@_here_``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from pipeline.schemas import schema_of
from planning.core.updater import ParticleFilter, ParticleFilterConfig
from planning.domains import DOMAINS
from planning.solvers.registry import SOLVERS

# Belief updaters by name, as the solver and domain registries: (class, frozen config dataclass).
UPDATERS: dict[str, tuple[type, type]] = {"particle_filter": (ParticleFilter, ParticleFilterConfig)}


def schema_from_dataclass(kind: str, name: str, config_cls: type) -> type:
    """A Hydra schema with ``name`` plus every field of the frozen library dataclass ``config_cls``."""
    return schema_of(config_cls, f"{config_cls.__name__}Schema", extra=(("name", str, field(default=name)),),
                     doc=f"Hydra schema of {kind}={name}: `name` plus the fields of {config_cls.__qualname__}.")


def schema_from_constructor(kind: str, name: str, cls: type) -> type:
    """A Hydra schema with ``name`` plus every keyword argument of ``cls.__init__`` (defaults included)."""
    return schema_of(cls, f"{cls.__name__}DomainSchema", extra=(("name", str, field(default=name)),),
                     doc=f"Hydra schema of {kind}={name}: `name` plus the keyword arguments of {cls.__qualname__}.")


@dataclass
class EvaluateConfig:
    """The evaluate stage (``conf/evaluate.yaml``): ``episodes`` seeded episodes of one solver on one domain."""

    domain: Any = MISSING
    """The domain group (``domain=<name>``); its fields are the domain constructor's keyword arguments."""
    solver: Any = MISSING
    """The solver group (``solver=<name>``); its fields are the solver's config dataclass."""
    updater: Any = MISSING
    """The belief updater group; ``updater.n_particles`` also sizes the initial belief."""
    paths: Any = MISSING
    """Where data lives (``conf/paths``)."""
    episodes: int = 100
    """Number of episodes; episode i is seeded from SeedSequence([seed, i])."""
    seed: int = 0
    """Root seed (a non-negative integer)."""
    progress: bool = True
    """Show a tqdm progress bar over episodes (on stderr)."""
    resume: bool = True
    """Reuse finished episodes from ``episodes.jsonl`` in the run dir when its config matches."""


def register_configs() -> None:
    """Store every schema in Hydra's ConfigStore; idempotent, so stages and tests may both call it."""
    cs = ConfigStore.instance()
    for name, (_, config_cls) in SOLVERS.items():
        cs.store(group="schema/solver", name=name, node=schema_from_dataclass("solver", name, config_cls))
    for name, domain_cls in DOMAINS.items():
        cs.store(group="schema/domain", name=name, node=schema_from_constructor("domain", name, domain_cls))
    for name, (_, config_cls) in UPDATERS.items():
        cs.store(group="schema/updater", name=name, node=schema_from_dataclass("updater", name, config_cls))
    cs.store(name="evaluate_schema", node=EvaluateConfig)
