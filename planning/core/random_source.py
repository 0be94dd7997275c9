"""A buffered view of a ``numpy.random.Generator`` for the planners' hot loops.

Calling ``Generator.random()`` or ``Generator.integers()`` once per draw costs 0.3-3 us of Python
overhead; a tree search makes millions of them. ``FastRandom`` draws blocks of uniforms and normals
from the explicit generator it wraps and hands them out one at a time, so every number still comes
from that generator (same seed, same numbers) at a fraction of the cost. It offers the subset of the
Generator API the domains and solvers use.
"""
from __future__ import annotations

import bisect
import itertools
import math

import numpy as np

_BLOCK = 8192


def _block(draw) -> list[float]:
    return draw(_BLOCK).tolist()


def _stream(draw):
    """The floats of ``draw(_BLOCK)`` blocks one at a time, each block drawn only when the previous one is
    used up (an iterator in C: taking one float is a ``__next__`` call, no Python frame)."""
    return itertools.chain.from_iterable(map(_block, itertools.repeat(draw)))


class FastRandom:
    """Buffered draws from an explicit ``numpy.random.Generator``.

    ``random()``: one uniform float in [0, 1); ``standard_normal()``: one standard normal float. Both are
    the ``__next__`` of a block stream (``_stream``), set per instance.
    """

    __slots__ = ("generator", "random", "standard_normal", "_normals")

    def __init__(self, generator: np.random.Generator) -> None:
        if not isinstance(generator, np.random.Generator):
            raise TypeError(f"FastRandom needs a numpy.random.Generator, got {type(generator).__name__}")
        self.generator = generator
        self.random = _stream(generator.random).__next__
        self._normals = _stream(generator.standard_normal)
        self.standard_normal = self._normals.__next__

    @classmethod
    def wrap(cls, rng: "np.random.Generator | FastRandom") -> "FastRandom":
        """``rng`` itself if already buffered, else a buffered view of it."""
        return rng if isinstance(rng, FastRandom) else cls(rng)

    def normal(self, loc: float = 0.0, scale: float = 1.0) -> float:
        """One normal float with mean ``loc`` and standard deviation ``scale``."""
        return loc + scale * self.standard_normal()

    def integers(self, high: int) -> int:
        """One integer uniform in [0, high)."""
        return min(int(self.random() * high), high - 1)

    def choice_index(self, cumulative: list[float]) -> int:
        """An index drawn with probabilities given by an increasing cumulative list ending at the total:
        the first i with cumulative[i] > u * total (the last index if none)."""
        return min(bisect.bisect_right(cumulative, self.random() * cumulative[-1]), len(cumulative) - 1)

    def skip_normals(self, k: int) -> None:
        """Advance the normal stream by ``k`` draws, exactly as ``k`` calls of ``standard_normal`` would."""
        if k > 0:
            next(itertools.islice(self._normals, k, k), None)

    def exponential(self) -> float:
        """One standard exponential float."""
        return -math.log(1.0 - self.random())
