"""Action schemas: a sequence of discrete choices followed by bounded continuous parameters.

An action is a plain tuple: the chosen option of each discrete choice in order, then one float per
continuous parameter that the chosen discrete prefix declares, e.g. ``("right", 0.73)`` or ``("stop",)``.
Tuples hash fast and compare by value, which the tree searches rely on.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Callable, Hashable, Sequence

import numpy as np

Action = tuple
DiscretePrefix = tuple


@dataclass(frozen=True)
class DiscreteChoice:
    """One discrete decision of an action, e.g. the controller name or the target object."""

    name: str
    options: tuple[Hashable, ...]

    def __post_init__(self) -> None:
        if not self.options:
            raise ValueError(f"DiscreteChoice {self.name!r}: options must not be empty")


@dataclass(frozen=True)
class ContinuousParam:
    """One bounded real parameter of an action, e.g. a step length in metres."""

    name: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if not self.low <= self.high:
            raise ValueError(f"ContinuousParam {self.name!r}: low={self.low} must be <= high={self.high}")


@dataclass(frozen=True)
class ActionSchema:
    """Discrete choices, then the continuous parameters of the chosen discrete prefix.

    ``continuous`` maps a full discrete prefix to its parameters; a prefix missing from it has none.
    ``sampler`` optionally replaces the uniform draw of continuous parameters (a domain's bias, e.g.
    an affordance heatmap); it takes ``(prefix, rng)`` and returns the parameter values.
    """

    discrete: tuple[DiscreteChoice, ...]
    continuous: dict[DiscretePrefix, tuple[ContinuousParam, ...]] = field(default_factory=dict)
    sampler: Callable[[DiscretePrefix, object], tuple[float, ...]] | None = None

    def __post_init__(self) -> None:
        if not self.discrete:
            raise ValueError("ActionSchema needs at least one discrete choice")
        valid = set(self.prefixes())
        for prefix in self.continuous:
            if prefix not in valid:
                raise ValueError(f"ActionSchema.continuous: {prefix!r} is not a discrete prefix of this schema")
        object.__setattr__(self, "_prefixes", tuple(self.prefixes()))

    def prefixes(self) -> list[DiscretePrefix]:
        """Every combination of discrete options, in schema order."""
        return list(itertools.product(*(c.options for c in self.discrete)))

    def params(self, prefix: DiscretePrefix) -> tuple[ContinuousParam, ...]:
        """The continuous parameters the discrete ``prefix`` takes (possibly none)."""
        return self.continuous.get(prefix, ())

    @property
    def is_discrete(self) -> bool:
        """True when no prefix takes continuous parameters (the action set is finite)."""
        return not any(self.continuous.values())

    def sample_continuous(self, prefix: DiscretePrefix, rng) -> tuple[float, ...]:
        """Draw the continuous parameters of ``prefix``: the domain's sampler or uniform in bounds."""
        params = self.params(prefix)
        if not params:
            return ()
        if self.sampler is not None:
            return tuple(self.sampler(prefix, rng))
        return tuple(p.low + (p.high - p.low) * rng.random() for p in params)

    def sample(self, rng) -> Action:
        """A uniformly random action: uniform prefix, then its continuous parameters."""
        prefixes = self._prefixes  # type: ignore[attr-defined]
        prefix = prefixes[rng.integers(len(prefixes))]
        return prefix + self.sample_continuous(prefix, rng)

    def discretize(self, values_per_param: int) -> list[Action]:
        """A finite action set: each continuous parameter on ``values_per_param`` evenly spaced values."""
        if values_per_param < 1:
            raise ValueError(f"values_per_param must be >= 1, got {values_per_param}")
        actions: list[Action] = []
        for prefix in self.prefixes():
            grids = [
                np.linspace(p.low, p.high, values_per_param) if values_per_param > 1 else [0.5 * (p.low + p.high)]
                for p in self.params(prefix)
            ]
            actions.extend(prefix + tuple(float(v) for v in combo) for combo in itertools.product(*grids))
        return actions

    def split(self, action: Action) -> tuple[DiscretePrefix, tuple[float, ...]]:
        """Split an action tuple into its discrete prefix and continuous values."""
        n = len(self.discrete)
        return tuple(action[:n]), tuple(action[n:])

    def validate(self, action: Action) -> None:
        """Raise ValueError naming what is wrong if ``action`` does not fit this schema."""
        prefix, values = self.split(tuple(action))
        for choice, option in zip(self.discrete, prefix):
            if option not in choice.options:
                raise ValueError(f"action {action!r}: {choice.name}={option!r} not in {choice.options}")
        params = self.params(prefix)
        if len(values) != len(params):
            raise ValueError(f"action {action!r}: expected {len(params)} continuous values for {prefix}")
        for p, v in zip(params, values):
            if not p.low <= v <= p.high:
                raise ValueError(f"action {action!r}: {p.name}={v} outside [{p.low}, {p.high}]")


def finite_actions(schema: ActionSchema, values_per_param: int = 1) -> Sequence[Action]:
    """The schema's actions if finite, else its discretization with ``values_per_param`` values."""
    return schema.prefixes() if schema.is_discrete else schema.discretize(values_per_param)
