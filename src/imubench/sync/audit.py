"""Audit a dataset's own synchronisation and alignment against physics (pure numpy; no I/O, no printing).

A dataset that ships its reference already synchronised and aligned to its IMU (BROAD: ``opt_quat``
is ``q_enu_imu`` on the IMU's time base) claims a clock offset of 0, no drift, ``q_body`` the identity
and a world whose axes are the named earth convention's (ENU: magnetic north along +y). The physics
method (:func:`imubench.sync.physics.measure_physics`) measures each of these from the raw gyro,
accelerometer and magnetometer alone, with an uncertainty; :func:`audit` reports per recording each
parameter's deviation from the claim, its 1-sigma, and a verdict:

* ``agrees``: within ``k_sigma`` of its uncertainty (and within the tolerance, for the rotations);
* ``differs``: beyond both: the dataset's claim is off by the deviation;
* ``not identified``: this recording does not measure it (the reason is given).

BROAD's first finding is its clock: every trial's optical stream is 1/240 s early (docs/sync.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.series import AttitudeSeries, ImuSeries


@dataclass(frozen=True)
class AuditSettings:
    """When a deviation counts (seconds, ppm, degrees).

    Attributes:
        k_sigma: a deviation beyond this many of its 1-sigma is one the data see.
        offset_tol_s, drift_tol_ppm, body_tol_deg, north_tol_deg: and beyond these, one that matters.
    """

    k_sigma: float = 3.0
    offset_tol_s: float = 0.001
    drift_tol_ppm: float = 20.0
    body_tol_deg: float = 1.0
    north_tol_deg: float = 1.0


@dataclass(frozen=True)
class Parameter:
    """One parameter of one recording: the deviation of the dataset's claim from physics, its 1-sigma, the verdict."""

    name: str
    unit: str
    deviation: float
    sigma: float
    verdict: str
    reason: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "unit": self.unit, "deviation": self.deviation, "sigma": self.sigma, "verdict": self.verdict,
                "reason": self.reason}


@dataclass(frozen=True)
class RecordingAudit:
    """The audit of one recording: its name and its parameters (``offset``, ``drift``, ``q_body``, ``north``)."""

    name: str
    parameters: tuple[Parameter, ...]
    flags: tuple[str, ...] = ()

    def __getitem__(self, name: str) -> Parameter:
        return next(p for p in self.parameters if p.name == name)

    def as_dict(self) -> dict[str, Any]:
        return {"recording": self.name, "parameters": [p.as_dict() for p in self.parameters], "flags": list(self.flags)}


def _verdict(deviation: float, sigma: float, k_sigma: float, tol: float) -> str:
    if not math.isfinite(sigma):
        return "not identified"
    return "differs" if abs(deviation) > k_sigma * sigma and abs(deviation) > tol else "agrees"


def audit_recording(name: str, reference: AttitudeSeries, imu: ImuSeries, *, convention: str = "enu",
                    settings: AuditSettings = AuditSettings(), physics: Any = None) -> RecordingAudit:
    """Audit one recording whose ``reference`` (``q_world_body`` in earth ``convention``, on the IMU's clock)
    is claimed synchronised and aligned to ``imu`` (raw, the body's frame): the clock offset (seconds,
    ``t_ref - t_dev``; the claim 0), the drift (ppm; 0), ``q_body`` (the claim: the identity; its angle,
    degrees) and north (the heading of the measured field against the convention's north, degrees).
    ``physics``: :class:`~imubench.sync.physics.PhysicsSettings`."""
    from imubench.sync.physics import PhysicsSettings, measure_physics

    s = settings
    m = measure_physics(reference, imu, physics or PhysicsSettings())
    c = m.clock
    params = [
        Parameter("offset", "ms", c.offset_s * 1e3, c.offset_sigma_s * 1e3, _verdict(c.offset_s, c.offset_sigma_s, s.k_sigma, s.offset_tol_s)),
        Parameter("drift", "ppm", c.drift_ppm, c.drift_sigma_ppm if c.drift_identifiable else float("nan"),
                  _verdict(c.drift_ppm, c.drift_sigma_ppm, s.k_sigma, s.drift_tol_ppm) if c.drift_identifiable else "not identified",
                  "" if c.drift_identifiable else "too short to measure a drift"),
    ]
    body = float(np.degrees(rot.angle_between(m.q_body, [1.0, 0.0, 0.0, 0.0])))
    params.append(Parameter("q_body", "deg", body, m.body_deg if not m.body_failure else float("nan"),
                            "not identified" if m.body_failure else _verdict(body, m.body_deg, s.k_sigma, s.body_tol_deg),
                            "; ".join(r.split(":")[0] for r in m.body_failure)))
    if m.field_world_uT is None:
        params.append(Parameter("north", "deg", float("nan"), float("nan"), "not identified", "no magnetometer"))
    else:
        q_world = earth.q_world_earth_from(convention, m.field_world_uT, m.up_world)  # the claim: the identity
        twist = np.array([q_world[0], 0.0, 0.0, q_world[3]])
        north = float(np.degrees(2.0 * math.atan2(twist[3], twist[0])))
        north = (north + 180.0) % 360.0 - 180.0
        failed = m.field_failure
        params.append(Parameter("north", "deg", north, float("nan") if failed else m.north_deg,
                                "not identified" if failed else _verdict(north, m.north_deg, s.k_sigma, s.north_tol_deg),
                                "; ".join(r.split(":")[0] for r in failed)))
    return RecordingAudit(name, tuple(params), tuple(f for f in m.flags if not f.startswith("latency_not_declared")))


@dataclass(frozen=True)
class Audit:
    """Every recording's audit, and the finding across them: each parameter's mean deviation over the
    recordings that identify it, weighted by their uncertainties, with its 1-sigma."""

    recordings: tuple[RecordingAudit, ...]

    def summary(self) -> dict[str, dict[str, float]]:
        out = {}
        for name in ("offset", "drift", "q_body", "north"):
            p = [r[name] for r in self.recordings if r[name].verdict != "not identified" and r[name].sigma > 0]
            if not p:
                continue
            w = np.array([1.0 / x.sigma**2 for x in p])
            mean = float(np.sum(w * [x.deviation for x in p]) / w.sum())
            spread = float(np.std([x.deviation for x in p], ddof=1)) if len(p) > 1 else float("nan")
            out[name] = {"mean": mean, "sigma": float(1.0 / math.sqrt(w.sum())), "spread": spread, "recordings": len(p),
                         "differs": sum(x.verdict == "differs" for x in p), "unit": p[0].unit}
        return out

    def as_dict(self) -> dict[str, Any]:
        return {"recordings": [r.as_dict() for r in self.recordings], "summary": self.summary()}


def audit(recordings: Sequence[tuple[str, AttitudeSeries, ImuSeries]], *, convention: str = "enu",
          settings: AuditSettings = AuditSettings(), physics: Any = None) -> Audit:
    """:func:`audit_recording` of each ``(name, reference, imu)``."""
    return Audit(tuple(audit_recording(n, r, i, convention=convention, settings=settings, physics=physics) for n, r, i in recordings))


def table_rows(result: Audit) -> list[Mapping[str, Any]]:
    """One row per recording and parameter: what the table and the CSV show."""
    return [{"recording": r.name, "parameter": p.name, "deviation": p.deviation, "sigma": p.sigma, "unit": p.unit, "verdict": p.verdict,
             "reason": p.reason} for r in result.recordings for p in r.parameters]
