"""Observation keys: how tree searches branch on observations."""
from __future__ import annotations

from typing import Hashable


def discretize_observation(obs, width: float) -> Hashable:
    """A hashable bin key for ``obs``: floats are binned to multiples of ``width``, recursively in tuples.

    Strings, ints, bools and None are returned unchanged, so discrete observations keep their identity.
    """
    if isinstance(obs, float):
        return round(obs / width)
    if isinstance(obs, tuple):
        return tuple(discretize_observation(o, width) for o in obs)
    return obs
