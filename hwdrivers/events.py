"""What drivers and recorders report as it happens: bus errors, reconnects, silent devices, losses."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Event:
    """One thing a driver saw, at a host time (seconds, ``time.time()``)."""

    host_time_s: float
    kind: str
    detail: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"host_time_s": self.host_time_s, "kind": self.kind, "detail": self.detail}


class EventLog:
    """Events in order, each also passed to ``on_event`` (for a live display) when given."""

    def __init__(self, on_event: Callable[[Event], None] | None = None) -> None:
        self.events: list[Event] = []
        self._on_event = on_event

    def add(self, kind: str, detail: str = "") -> Event:
        ev = Event(time.time(), kind, detail)
        self.events.append(ev)
        if self._on_event is not None:
            self._on_event(ev)
        return ev
