"""A device aligned by a rig: every rotation from the rig calibration, only the clock from this recording, and the rig
checked against what this recording identifies itself (:func:`rig_check`)."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.alignment import Alignment
from imubench.sync.physics.clock import GyroClock, clock_diagnostics, curves, gyro_clock
from imubench.sync.physics.disturbance import field_check
from imubench.sync.physics.heading import world_for
from imubench.sync.physics.measure import measure_physics
from imubench.sync.physics.method import same_samples, signed
from imubench.sync.physics.settings import PhysicsSettings
from imubench.sync.rig import Rig

FloatArray = NDArray[np.float64]

#: A rig and a recording that disagree by more than this many of their combined 1-sigmas on a quantity the recording
#: identifies itself are said to (``rig_disagrees``): the rig is of another session (a mount moved, another room).
RIG_CHECK_SIGMAS = 2.0


def rig_check(rig: Rig, name: str, reference: AttitudeSeries, imu: ImuSeries, clock: GyroClock, settings: PhysicsSettings,
              latency_s: Mapping[str, Any] | None) -> dict[str, Any]:
    """The rig against what this recording identifies itself (physics on ``imu`` against ``reference`` on ``clock``): the
    vertical (where the recording tells the world's tilt from the accelerometer's), north and the field's dip (where
    the field is one fixed field the recording identifies) and device ``name``'s q_body (where the motion turns about
    every axis). Each compared quantity: the two values' angle, the most allowed (:data:`RIG_CHECK_SIGMAS` of their
    combined 1-sigma) and, where it is beyond, the rotations that take the rig's to the recording's (``world_rotvec``,
    reference world; ``body_rotvec``, reference body), for the score's gate (:func:`imubench.pipeline.score_sigma.gate`)."""
    try:
        m = measure_physics(reference, imu, settings, latency_s=latency_s, clock=clock)
    except ImubenchError as err:
        return {"checked": [], "unchecked": f"physics could not measure this recording: {err.message}"}
    out: dict[str, Any] = {"checked": []}
    disagree: list[str] = []
    world = np.zeros(3)
    d = rig.devices[name]

    def compare(what: str, angle: float, rig_sigma: float, own_sigma: float) -> bool:
        sigmas = [v for v in (rig_sigma, own_sigma) if np.isfinite(v)]
        allowed = RIG_CHECK_SIGMAS * math.hypot(*sigmas) if sigmas else float("nan")
        out["checked"].append({"quantity": what, "angle_deg": angle, "allowed_deg": allowed})
        beyond = bool(np.isfinite(allowed) and angle > allowed)
        if beyond:
            disagree.append(f"{what} {angle:.2f} deg apart (at most {allowed:.2f} from their 1-sigmas)")
        return beyond

    up = m.up_world
    tilt = rot.rotvec_between(rig.up_world, up)  # the rotation of the world that takes the rig's vertical to this recording's
    if m.vertical is not None and m.vertical.identified == 2:
        if compare("vertical", float(np.degrees(np.linalg.norm(tilt))), rig.tilt_deg, max(m.vertical.tilt_sigma_deg)):
            world = tilt
    if m.field_world_uT is not None and not m.field_failure:
        # the two earth frames (up and north) in the reference world: beyond the tilt, a turn about the vertical
        north, _ = earth.heading_and_tilt_deg(earth.q_world_earth_from("enu", m.field_world_uT, up),
                                              earth.q_world_earth_from("enu", rig.field_world_uT, rig.up_world), "enu")
        if compare("north", abs(north), rig.north_deg, m.north_deg):
            world = rot.to_rotvec(rot.multiply(rot.from_rotvec(up * math.radians(north)), rot.from_rotvec(world)))
        compare("the field's dip", abs(earth.dip_deg(m.field_world_uT, up) - earth.dip_deg(rig.field_world_uT, rig.up_world)), rig.north_deg,
                m.north_deg)
    if not m.single_axis and not m.body_failure:
        between = rot.multiply(rot.conjugate(d.q_body), m.q_body)  # the reference-body rotation from the rig's q_body to this one's
        if compare("q_body", float(np.degrees(rot.angle(between))), d.body_deg, m.body_deg):
            out["body_rotvec"] = rot.to_rotvec(between).tolist()
    if np.any(world):
        out["world_rotvec"] = world.tolist()
    if disagree:
        out["disagrees"] = disagree
    return out


def align_rig(
    reference: AttitudeSeries,
    device: AttitudeSeries,
    imu: ImuSeries,
    rig: Rig,
    name: str,
    settings: PhysicsSettings = PhysicsSettings(),
    *,
    latency_s: Mapping[str, Any] | None = None,
) -> Alignment:
    """``device``'s alignment with every rotation from ``rig`` (its device ``name``'s ``q_body``; ``q_world``
    from the rig's vertical and north in ``device.parent``'s convention) and only the clock from this
    recording: the raw gyro ``imu`` against ``reference``, the declared latency taken out. The rig is checked against
    what this recording identifies (:func:`rig_check`: flag ``rig_disagrees``)."""
    start = time.perf_counter()
    same_samples(device, imu)
    clock = gyro_clock(reference, imu, settings, latency_s=latency_s)
    d = rig.devices[name]
    q_world, flag = world_for(device, rig.field_world_uT, rig.up_world, reference, d.q_body, clock, settings, imu.source)
    flags = clock.flags + ((flag,) if flag else ())
    diagnostics = {**clock_diagnostics(clock, latency_s is not None, settings, reference), "observable": True, "rig": rig.recording,
                   "earth_convention": earth.convention_of(device.parent) or "", "body_from": f"rig ({d.method})"}
    if rig.weak:
        flags += tuple(f"rig_weak: {w} in the rig's calibration, accepted as weak; its 1-sigma is carried into the score" for w in rig.weak)
    if imu.mag_uT is not None:  # the rig's rotations need no field; a disturbed one is still said
        check = field_check(reference, imu, clock, rot.to_matrix(d.q_body), settings)
        diagnostics.update(check.as_dict())
        flags += tuple(f"{reason} (the estimator's magnetometer is disturbed; the rig's rotations are not)" for reason in check.reasons(settings))
    if not clock.failure:
        diagnostics["rig_check"] = checked = rig_check(rig, name, reference, imu, clock, settings, latency_s)
        if checked.get("disagrees"):
            flags += ("rig_disagrees: this recording does not measure the rig's rotations: " + "; ".join(checked["disagrees"])
                      + ": a rig of another session (a mount that moved, another room's north or vertical)?",)
    return Alignment(
        signed(q_world), signed(d.q_body), clock.offset_s, clock.drift_ppm, "rig",
        uncertainty={"offset_s": clock.offset_sigma_s, "drift_ppm": clock.drift_sigma_ppm, "world_deg": float("nan") if flag else rig.north_deg,
                     "body_deg": d.body_deg, "body_definition_deg": d.body_definition_deg, "tilt_deg": rig.tilt_deg},
        diagnostics=diagnostics,
        flags=flags,
        runtime_s=time.perf_counter() - start,
        status="failed" if clock.failure else "ok",
        failure=clock.failure,
        curves=curves(clock),
    )
