"""A rig calibration: the rotations and the field of one rig, measured once on a rotation-rich recording
and held for the rig's other recordings, so that scoring them fits nothing but the clock.

A rig is the L-frame with its devices mounted, in one motion-capture room: its devices' mountings
(``q_body``), the room's vertical and the magnetic field in the reference world do not change
between trials. ``imubench calibrate`` measures them on a free-rotation recording (trial B) by
physics (:mod:`imubench.sync.physics`): where the motion turns about every axis, the field and each
raw device's ``q_body`` are seen from every side, which single-axis trials cannot do. An
attitude-only device (the InertiaCube3) gets ``q_world`` from the rig's vertical and north in its
declared earth convention, and its ``q_body``, with that held, from its samples of the calibration
recording where the rig turns slowly (its filter's dynamic errors are smallest there). A recording scored with the rig (method ``rig``) then takes every rotation from it.

The rig file is JSON (``schema: imubench-rig``, ``schema_version`` 1; docs/results.md). Pure numpy;
no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError

SCHEMA = "imubench-rig"
SCHEMA_VERSION = 1
KINDS = ("raw-imu", "attitude")

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class RigDevice:
    """One device of a rig.

    Attributes:
        kind: ``"raw-imu"`` (its raw data were calibrated) or ``"attitude"`` (its attitude output was).
        frame: the device's sensor frame (a raw stream's frame, an attitude's child frame): a rig
            file is refused for a device whose frame differs.
        q_body: ``q_dev_refbody``, [w, x, y, z].
        body_deg: its 1-sigma uncertainty, degrees.
        earth: an attitude device's earth frame (its attitude's parent), which fixes the convention
            its ``q_world`` is built in; empty for a raw device (any estimator's convention is built
            from the rig's field when it is scored).
        method: how ``q_body`` was measured (``"physics"``, ``"q_world from the rig; q_body on N slow samples"``).
        body_definition_deg: how far another definition of the device frame may lie from ``q_body``, degrees
            (:attr:`imubench.sync.physics.Measurement.body_definition_deg` of the calibration; NaN where not measured).
    """

    kind: str
    frame: str
    q_body: FloatArray
    body_deg: float
    earth: str = ""
    method: str = ""
    body_definition_deg: float = float("nan")

    def __post_init__(self) -> None:
        q = rot.normalized(np.asarray(self.q_body, dtype=float), source="rig q_body")
        object.__setattr__(self, "q_body", q if q[0] >= 0 else -q)  # one sign: q and -q are the same rotation


@dataclass(frozen=True)
class Rig:
    """A rig calibration (see the module's description).

    Attributes:
        reference_frame, reference_body: the reference's frames (``q_refworld_refbody``).
        field_world_uT: the magnetic field in the reference world, microtesla.
        up_world: the vertical (up) in the reference world, a unit vector.
        north_deg: 1-sigma of the field's heading, degrees.
        devices: device name -> :class:`RigDevice`.
        recording: the calibration recording.
        diagnostics: what the calibration measured besides (per device: field, hard iron, residuals).
        source: the rig file it was read from (for error messages; not saved).
        tilt_deg: 1-sigma of ``up_world``'s tilt (each horizontal component), degrees (NaN: not stated, an older file).
        weak: what the calibration recording did not identify to the tolerance (the calibration was told to
            accept it): each names the quantity, its 1-sigma and the tolerance. Its 1-sigmas stay in the rig, so every
            score with it carries them (:mod:`imubench.pipeline.score_sigma`).
    """

    reference_frame: str
    reference_body: str
    field_world_uT: FloatArray
    up_world: FloatArray
    north_deg: float
    devices: Mapping[str, RigDevice]
    recording: str = ""
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""
    tilt_deg: float = float("nan")
    weak: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        up = np.asarray(self.up_world, dtype=float)
        object.__setattr__(self, "up_world", up / np.linalg.norm(up))
        object.__setattr__(self, "field_world_uT", np.asarray(self.field_world_uT, dtype=float))
        object.__setattr__(self, "devices", MappingProxyType(dict(self.devices)))
        object.__setattr__(self, "diagnostics", MappingProxyType(dict(self.diagnostics)))

    @property
    def north_heading_deg(self) -> float:
        """Magnetic north in the reference world, degrees from +x towards +y."""
        return math.degrees(math.atan2(self.field_world_uT[1], self.field_world_uT[0]))

    def q_world(self, earth_frame: str) -> FloatArray | None:
        """``q_refworld_devearth`` of an estimator's magnetic earth frame (``*_enu``, ``*_ned``, ``*_nwu``)
        from the rig's vertical and north; None for a frame without a convention (no magnetic north)."""
        convention = earth.convention_of(earth_frame)
        if convention is None:
            return None
        return earth.q_world_earth_from(convention, self.field_world_uT, self.up_world)

    def check(self, reference_frames: tuple[str, str], devices: Mapping[str, tuple[str, str]]) -> None:
        """Refuse this rig for a recording it was not made for: ``devices`` maps each device to be scored
        to (its kind, its sensor frame); the reference's frames must match too."""
        where = self.source or None
        if tuple(reference_frames) != (self.reference_frame, self.reference_body):
            raise ImubenchError(f"this rig was calibrated against a reference {self.reference_frame} <- {self.reference_body}, "
                                f"not {reference_frames[0]} <- {reference_frames[1]}: a rig file of another rig?", source=where)
        for name, (kind, frame) in devices.items():
            if name not in self.devices:
                raise ImubenchError(f"the rig has no device {name!r} (it has {sorted(self.devices)}): a rig file of another rig?", source=where)
            d = self.devices[name]
            if frame != d.frame:
                raise ImubenchError(f"device {name!r}: its frame is {frame!r}, the rig's is {d.frame!r}: a rig file of another rig?", source=where)
            if d.kind == "raw-imu" and kind != "raw-imu":
                raise ImubenchError(f"device {name!r} was calibrated from its raw data: score it from its raw data, through an estimator",
                                    source=where, option="estimator")

    def as_dict(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION,
            "recording": self.recording,
            "reference": {"frame": self.reference_frame, "body": self.reference_body},
            "field_world_uT": self.field_world_uT.tolist(),
            "north_heading_deg": self.north_heading_deg,
            "dip_deg": earth.dip_deg(self.field_world_uT, self.up_world),
            "up_world": self.up_world.tolist(),
            "uncertainty": {"north_deg": self.north_deg, "tilt_deg": self.tilt_deg},
            "weak": list(self.weak),
            "devices": {name: {"kind": d.kind, "frame": d.frame, "q_body_wxyz": d.q_body.tolist(), "uncertainty": {"body_deg": d.body_deg, "body_definition_deg": d.body_definition_deg},
                               "earth": d.earth, "method": d.method} for name, d in self.devices.items()},
            "diagnostics": dict(self.diagnostics),
        }

    @classmethod
    def from_dict(cls, doc: Any, source: str = "") -> Rig:
        """A rig saved by :meth:`as_dict`; anything else is an error naming ``source``."""
        where = source or None
        if not isinstance(doc, Mapping) or doc.get("schema") != SCHEMA:
            raise ImubenchError(f"not a rig file: expected \"schema\": \"{SCHEMA}\" (written by imubench calibrate)", source=where)
        if doc.get("schema_version") != SCHEMA_VERSION:
            raise ImubenchError(f"rig schema_version {doc.get('schema_version')!r} is not {SCHEMA_VERSION}", source=where)
        try:
            devices = {}
            for name, d in doc["devices"].items():
                if d["kind"] not in KINDS:
                    raise ValueError(f"devices.{name}.kind {d['kind']!r} is not one of {KINDS}")
                devices[name] = RigDevice(d["kind"], str(d["frame"]), np.asarray(d["q_body_wxyz"], dtype=float),
                                          _number(d.get("uncertainty", {}).get("body_deg")),
                                          str(d.get("earth", "")), str(d.get("method", "")),
                                          _number(d.get("uncertainty", {}).get("body_definition_deg")))
            field_uT = np.asarray(doc["field_world_uT"], dtype=float)
            up = np.asarray(doc["up_world"], dtype=float)
            if field_uT.shape != (3,) or up.shape != (3,) or not np.isfinite(field_uT).all() or not np.isfinite(up).all() or np.linalg.norm(up) == 0:
                raise ValueError("field_world_uT and up_world must be 3 finite numbers each")
            weak = doc.get("weak", [])
            if not isinstance(weak, list) or not all(isinstance(w, str) for w in weak):
                raise ValueError("weak must be a list of strings")
            return cls(str(doc["reference"]["frame"]), str(doc["reference"]["body"]), field_uT, up,
                       _number(doc.get("uncertainty", {}).get("north_deg")), devices,
                       str(doc.get("recording", "")), doc.get("diagnostics", {}), source,
                       _number(doc.get("uncertainty", {}).get("tilt_deg")), tuple(weak))
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise ImubenchError(f"not a valid rig file: {err}", source=where) from None


def _number(value: Any) -> float:
    """A saved uncertainty: JSON null (NaN when written) is NaN."""
    return float("nan") if value is None else float(value)
