"""A device's declared sensor latency: how old its raw samples are at their stamps, seconds.

No recording can tell a sensor's own delay (the group delay of its low-pass filters, its
conversion time) from a clock offset: a device declares it (a datasheet, the virtual lab's
models), in a recording folder's manifest (``"latency_s"`` of a device, docs/formats.md), and
the physics alignment takes it out of the clock, so that the delay is scored as the device's
error rather than hidden in the offset.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from imubench.core.errors import ImubenchError

#: The sensors a latency may be declared for, and their names in a manifest.
SENSORS = ("gyr", "acc", "mag")


@dataclass(frozen=True)
class SensorLatency:
    """A device's declared sensor latency, seconds: how old each sensor's samples are at their stamps.

    Attributes:
        gyr_s: the gyro's, one per axis (x, y, z) (the axes' low-pass filters may differ).
        acc_s: the accelerometer's.
        mag_s: the magnetometer's.
    """

    gyr_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    acc_s: float = 0.0
    mag_s: float = 0.0

    def as_dict(self) -> dict[str, list[float] | float]:
        """As a manifest and a result's diagnostics write it: ``{"gyr": [x, y, z], "acc": s, "mag": s}``."""
        return {"gyr": list(self.gyr_s), "acc": self.acc_s, "mag": self.mag_s}


def parse_latency(value: Any, where: str = "latency_s") -> SensorLatency:
    """A declared sensor latency (seconds) from what a manifest holds (or a :class:`SensorLatency`, as it is).

    ``value`` is one number for every sensor, or an object with any of ``gyr`` (one number, or
    one per gyro axis), ``acc``, ``mag``; a missing sensor has latency 0. ``where`` names it in an error.
    """
    if isinstance(value, SensorLatency):
        value = value.as_dict()

    def number(v: Any, name: str = "") -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0.0 <= float(v) < 1.0):
            raise ImubenchError(f"{where}{'.' + name if name else ''}: expected a latency in seconds in [0, 1), got {v!r}")
        return float(v)

    if isinstance(value, (int, float)) and not isinstance(value, bool):
        s = number(value)
        return SensorLatency((s, s, s), s, s)
    if not isinstance(value, Mapping):
        raise ImubenchError(f"{where}: expected seconds, or an object with gyr, acc, mag, got {value!r}")
    unknown = set(value) - set(SENSORS)
    if unknown:
        raise ImubenchError(f"{where}: unknown sensors {sorted(unknown)} (known: {', '.join(SENSORS)})")
    gyr = value.get("gyr", 0.0)
    gyr3 = [number(v, f"gyr[{k}]") for k, v in enumerate(gyr)] if isinstance(gyr, (list, tuple)) else [number(gyr, "gyr")] * 3
    if len(gyr3) != 3:
        raise ImubenchError(f"{where}.gyr: expected one latency or three (x, y, z), got {len(gyr3)}")
    return SensorLatency((gyr3[0], gyr3[1], gyr3[2]), number(value.get("acc", 0.0), "acc"), number(value.get("mag", 0.0), "mag"))
