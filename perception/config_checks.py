"""Field checks shared by the library's frozen config dataclasses (``__post_init__``), and strict JSON.

Messages follow the project's form ``RenderJob.views=0 must be >= 1``: the class, the field, the value and
what is allowed, so a stage config's typo reads the same whichever dataclass catches it.
"""
from __future__ import annotations

import json
from typing import Any


def is_count_at_least(value: Any, minimum: int) -> bool:
    """Whether ``value`` is an integer >= ``minimum`` (a bool is not a count)."""
    return not isinstance(value, bool) and isinstance(value, int) and value >= minimum


def check_at_least(config: Any, minimum: int, *names: str) -> None:
    """Each field ``names`` of ``config`` must be an integer >= ``minimum`` (a bool is not a count)."""
    for name in names:
        value = getattr(config, name)
        if not is_count_at_least(value, minimum):
            raise ValueError(f"{type(config).__name__}.{name}={value!r} must be an integer >= {minimum}")


def check_positive(config: Any, *names: str) -> None:
    """Each field ``names`` of ``config`` must be a number > 0."""
    for name in names:
        if not getattr(config, name) > 0:
            raise ValueError(f"{type(config).__name__}.{name}={getattr(config, name)} must be > 0")


def check_non_negative(config: Any, *names: str) -> None:
    """Each field ``names`` of ``config`` must be a number >= 0."""
    for name in names:
        if getattr(config, name) < 0:
            raise ValueError(f"{type(config).__name__}.{name}={getattr(config, name)} must be >= 0")


def check_unit_interval(config: Any, *names: str) -> None:
    """Each field ``names`` of ``config`` must be a probability, in [0, 1]."""
    for name in names:
        if not 0.0 <= getattr(config, name) <= 1.0:
            raise ValueError(f"{type(config).__name__}.{name}={getattr(config, name)} must be in [0, 1]")


def strict_dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps`` that refuses NaN and infinities (``ValueError``), so every file written is strict JSON."""
    return json.dumps(value, allow_nan=False, **kwargs)
