"""Wall-clock seconds per named phase of a loop, summed over its iterations."""
from __future__ import annotations

import time


class Laps:
    """``lap(name)`` adds the seconds since the previous ``lap`` (or ``restart``) to phase ``name``."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.restart()

    def restart(self) -> None:
        """Start timing the next phase now (what ran since the last lap is not counted)."""
        self._last = time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.add(name, now - self._last)
        self._last = now

    def add(self, name: str, seconds: float) -> None:
        self.seconds[name] = self.seconds.get(name, 0.0) + seconds
