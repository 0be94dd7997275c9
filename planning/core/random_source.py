"""A buffered view of a ``numpy.random.Generator`` for the planners' hot loops.

Calling ``Generator.random()`` or ``Generator.integers()`` once per draw costs 0.3-3 us of Python
overhead; a tree search makes millions of them. ``FastRandom`` draws blocks of uniforms and normals
from the explicit generator it wraps and hands them out one at a time, so every number still comes
from that generator (same seed, same numbers) at a fraction of the cost. It offers the subset of the
Generator API the domains and solvers use.
"""
from __future__ import annotations

import math

import numpy as np

_BLOCK = 8192


class FastRandom:
    """Buffered draws from an explicit ``numpy.random.Generator``."""

    __slots__ = ("generator", "_u", "_ui", "_n", "_ni")

    def __init__(self, generator: np.random.Generator) -> None:
        if not isinstance(generator, np.random.Generator):
            raise TypeError(f"FastRandom needs a numpy.random.Generator, got {type(generator).__name__}")
        self.generator = generator
        self._u: list[float] = []
        self._ui = 0
        self._n: list[float] = []
        self._ni = 0

    @classmethod
    def wrap(cls, rng: "np.random.Generator | FastRandom") -> "FastRandom":
        """``rng`` itself if already buffered, else a buffered view of it."""
        return rng if isinstance(rng, FastRandom) else cls(rng)

    def random(self) -> float:
        """One uniform float in [0, 1)."""
        i = self._ui
        if i >= len(self._u):
            self._u = self.generator.random(_BLOCK).tolist()
            i = 0
        self._ui = i + 1
        return self._u[i]

    def standard_normal(self) -> float:
        """One standard normal float."""
        i = self._ni
        if i >= len(self._n):
            self._n = self.generator.standard_normal(_BLOCK).tolist()
            i = 0
        self._ni = i + 1
        return self._n[i]

    def normal(self, loc: float = 0.0, scale: float = 1.0) -> float:
        """One normal float with mean ``loc`` and standard deviation ``scale``."""
        return loc + scale * self.standard_normal()

    def integers(self, high: int) -> int:
        """One integer uniform in [0, high)."""
        return min(int(self.random() * high), high - 1)

    def choice_index(self, cumulative: list[float]) -> int:
        """An index drawn with probabilities given by an increasing cumulative list ending at the total."""
        x = self.random() * cumulative[-1]
        lo, hi = 0, len(cumulative) - 1
        while lo < hi:
            mid = (lo + hi) // 2
            if cumulative[mid] > x:
                hi = mid
            else:
                lo = mid + 1
        return lo

    def exponential(self) -> float:
        """One standard exponential float."""
        return -math.log(1.0 - self.random())
