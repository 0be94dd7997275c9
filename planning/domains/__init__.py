"""The toy POMDP domains, chosen by name (``domain=tiger``).

``make_domain(name, **kwargs)`` builds one; an unknown name fails at once with the valid names.
"""
from __future__ import annotations

from planning.core.pomdp import POMDP
from planning.domains.extended_tiger import ExtendedTiger
from planning.domains.lightdark1d import LightDark1D
from planning.domains.lightdark2d import LightDark2D
from planning.domains.tiger import Tiger

DOMAINS: dict[str, type] = {
    "tiger": Tiger,
    "extended_tiger": ExtendedTiger,
    "lightdark1d": LightDark1D,
    "lightdark2d": LightDark2D,
}


def make_domain(name: str, **kwargs) -> POMDP:
    """The domain registered as ``name``, built with ``kwargs`` (its constructor's keyword arguments)."""
    cls = DOMAINS.get(name)
    if cls is None:
        raise ValueError(f"unknown domain {name!r}; valid domains: {', '.join(sorted(DOMAINS))}")
    return cls(**kwargs)


__all__ = ["DOMAINS", "ExtendedTiger", "LightDark1D", "LightDark2D", "Tiger", "make_domain"]
