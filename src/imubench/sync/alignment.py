"""One device's clock and frame alignment, and applying it to the device's attitude."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries


@dataclass(frozen=True)
class Alignment:
    """``q_ref(t_ref) = q_world * q_dev(t_dev) * q_body`` with ``t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev``.

    Attributes:
        q_world: ``q_refworld_devearth``, rotates the device's earth-frame coordinates into the
            reference world frame, [w, x, y, z].
        q_body: ``q_dev_refbody``, rotates the reference body's (L-frame) coordinates into the
            device frame, [w, x, y, z].
        offset_s: reference time of device time 0, seconds.
        drift_ppm: the device clock's rate error, parts per million.
        method: how it was found (``"truth"``, ``"fast"``, ``"ga-dtw"``, ...).
        uncertainty: 1-sigma uncertainties (``offset_s``, ``drift_ppm``, ``world_deg``,
            ``body_deg``); NaN where not determined.
        diagnostics: what the method reports about itself (observability, residuals, ...).
        flags: warnings a user must read (single-axis motion, drift not identifiable, ...).
        runtime_s: how long the method took.
    """

    q_world: NDArray[np.float64]
    q_body: NDArray[np.float64]
    offset_s: float
    drift_ppm: float
    method: str
    uncertainty: Mapping[str, float] = field(default_factory=dict)
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    flags: tuple[str, ...] = ()
    runtime_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("q_world", "q_body"):
            object.__setattr__(self, name, rot.normalized(np.asarray(getattr(self, name), dtype=float), source=f"alignment {name}"))
        object.__setattr__(self, "uncertainty", MappingProxyType(dict(self.uncertainty)))
        object.__setattr__(self, "diagnostics", MappingProxyType(dict(self.diagnostics)))

    def reference_time(self, t_dev_s: ArrayLike) -> NDArray[np.float64]:
        """Device timestamps mapped onto the reference clock, seconds."""
        return self.offset_s + (1.0 + self.drift_ppm * 1e-6) * np.asarray(t_dev_s, dtype=float)

    def apply(self, device: AttitudeSeries, reference: AttitudeSeries) -> AttitudeSeries:
        """``device`` (``q_devearth_dev`` on its clock) as ``reference``'s frames on the reference clock."""
        q = rot.multiply(rot.multiply(self.q_world, device.q_wxyz), self.q_body)
        return AttitudeSeries(
            self.reference_time(device.t_s),
            q,
            parent=reference.parent,
            child=reference.child,
            source=device.source,
            clock=reference.clock,
            gap_t_s=self.reference_time(device.gap_t_s) if len(device.gap_t_s) else (),
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "q_world_wxyz": self.q_world.tolist(),
            "q_body_wxyz": self.q_body.tolist(),
            "clock": {"offset_s": self.offset_s, "drift_ppm": self.drift_ppm},
            "uncertainty": dict(self.uncertainty),
            "observable": bool(self.diagnostics.get("observable", True)),
            "flags": list(self.flags),
            "diagnostics": dict(self.diagnostics),
            "runtime_s": self.runtime_s,
        }

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], source: str = "") -> Alignment:
        """An alignment saved by :meth:`as_dict` (``--alignment FILE``)."""
        try:
            return cls(
                np.asarray(doc["q_world_wxyz"], dtype=float),
                np.asarray(doc["q_body_wxyz"], dtype=float),
                float(doc["clock"]["offset_s"]),
                float(doc["clock"]["drift_ppm"]),
                str(doc.get("method", "saved")),
                uncertainty=doc.get("uncertainty", {}),
                diagnostics=doc.get("diagnostics", {}),
                flags=tuple(doc.get("flags", ())),
            )
        except (KeyError, TypeError, ValueError) as err:
            raise ImubenchError(f"not a saved alignment (q_world_wxyz, q_body_wxyz, clock.offset_s, clock.drift_ppm): {err}", source=source or None) from None


def alignment_from_truth(truth: Mapping[str, Any], device: str, earth_frame: str) -> Alignment:
    """The true alignment of ``device`` in a synthetic recording's ``truth.json`` document.

    ``earth_frame`` is the parent frame of the device attitude being aligned: a raw-IMU
    device's attitude comes from an estimator whose earth frame (``vqf_enu``, ``nwu``, ...)
    fixes ``q_world`` through the recorded magnetic north. An earth frame without a known
    convention (a 6D filter's arbitrary heading) has no true ``q_world``.
    """
    devices = truth.get("devices", {})
    if device not in devices:
        raise ImubenchError(f"the truth has no device {device!r}: it has {sorted(devices)}")
    d = devices[device]
    convention = earth.convention_of(earth_frame)
    frames = truth.get("earth_frames_wxyz", {})
    if convention is None or convention not in frames:
        raise ImubenchError(
            f"device {device!r}: its earth frame {earth_frame!r} is not one of {list(earth.CONVENTIONS)} (or *_enu, ...), "
            "so the truth cannot place it: use a magnetometer-aided estimator, or estimate the alignment"
        )
    return Alignment(np.asarray(frames[convention]), np.asarray(d["q_body_wxyz"]), float(d["offset_s"]), float(d["drift_ppm"]), "truth")
