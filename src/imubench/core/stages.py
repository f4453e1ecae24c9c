"""Where the time goes: the wall time of named stages of one run (pure Python)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


class Stages:
    """Seconds of wall time per named stage, in the order the stages first ran; a stage entered twice adds up.

    >>> stages = Stages()
    >>> with stages("estimate"):
    ...     pass
    >>> list(stages.seconds)
    ['estimate']
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - start
