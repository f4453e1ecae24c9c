"""The rig workflow: :func:`calibrate` measures a rig (:class:`~imubench.sync.rig.Rig`) on a rotation-rich
recording by physics, and the ``rig`` alignment method (:data:`METHOD`) scores the rig's other recordings
with every rotation from it and only the clock from the recording. Pure numpy; no I/O.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.latency import SensorLatency
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.alignment import Alignment
from imubench.sync.methods import AlignMethod, AlignOptions, AlignRequest, Fit, get, run_fit, settings_of, shifted, time_base
from imubench.sync.physics import PhysicsSettings, align_rig, measure_physics
from imubench.sync.rig import Rig, RigDevice

#: An attitude-only device's q_body is measured where the rig turns slower than this (rad/s): a filter's
#: dynamic errors (lag, tilt from an accelerometer that feels the swings) are smallest there.
SLOW_RATE_RAD_S = 0.5
MIN_SLOW_SAMPLES = 20


def _body_where_slow(reference: AttitudeSeries, device: AttitudeSeries, q_world: Any, fit: Alignment) -> tuple[Any, float, int]:
    """``q_body`` of an attitude-only device with ``q_world`` held, from its samples where the rig turns slowly
    (on ``fit``'s clock): the mean of ``(q_world q_dev)^-1 q_ref`` there, its RMS spread as the 1-sigma;
    (None, NaN, n) with too few such samples."""
    from imubench.core.resample import slerp_or_nan
    from imubench.sync.fast import rate_magnitude_at

    t_ref = fit.reference_time(device.t_s)
    q_ref = slerp_or_nan(reference, t_ref, 0.25)
    slow = np.isfinite(q_ref).all(axis=1) & (rate_magnitude_at(reference, t_ref) < SLOW_RATE_RAD_S)
    n = int(slow.sum())
    if n < MIN_SLOW_SAMPLES:
        return None, float("nan"), n
    b = rot.multiply(rot.conjugate(rot.multiply(q_world, device.q_wxyz[slow])), q_ref[slow])
    mean = rot.mean_rotation(b)
    return mean, rot.rms_angle_between(b, mean, degrees=True), n


#: What a recording that identifies a rig gives each quantity at most (1-sigma, degrees): a rig quantity this uncertain
#: would move a score by up to that much. BROAD's rotation trials: north 0.44 / 0.74, the vertical 0.13 / 0.19, q_body
#: 0.03 / 0.08 deg (02 / 07); its translation trials: north 7-8 deg.
RIG_TOLERANCE_DEG = 1.0
#: What the physics measurement of a calibration recording may fail for and still calibrate a weak rig: what it does not
#: identify, as against a field that is not one fixed field, or inputs that are wrong.
NOT_IDENTIFIED = ("north_not_identified", "body_not_identified")


def weaknesses(m: Any, name: str, tolerance_deg: float) -> list[str]:
    """What the physics measurement ``m`` (:class:`~imubench.sync.physics.Measurement`) of device ``name`` does not identify
    to ``tolerance_deg`` (1-sigma, degrees): each names the quantity, its 1-sigma and the tolerance."""
    out = []
    tilt = max(m.vertical.tilt_sigma_deg) if m.vertical is not None else float("nan")
    for what, sigma in (("north", m.north_deg), ("the vertical (the world's tilt)", tilt), ("q_body", m.body_deg)):
        if np.isfinite(sigma) and sigma > tolerance_deg:
            out.append(f"device {name!r}: {what} has a 1-sigma of {sigma:.2f} deg (at most {tolerance_deg:g})")
    if m.single_axis:
        out.append(f"device {name!r}: the recording turns about one axis (q_body about it from gravity, north's offset along it "
                   "from the prior)")
    return out


def calibrate(reference: AttitudeSeries, devices: Mapping[str, AttitudeSeries | ImuSeries], *,
              latency_s: Mapping[str, SensorLatency] | None = None, settings: Any = None,
              tolerance_deg: float = RIG_TOLERANCE_DEG) -> Rig:
    """A rig calibration from a rotation-rich recording of the rig (trial B): ``reference``
    (``q_refworld_refbody``) and its ``devices`` (raw IMU on their own clocks and frames, or attitudes
    ``q_devearth_dev``), with the raw devices' declared ``latency_s``. Each raw device's
    ``q_body`` and the field by physics, the rig's north from the raw devices' magnetometers; each
    attitude-only device's ``q_world`` from the rig's vertical and north in its declared earth
    convention and its ``q_body``, with that held, from its samples where the rig turns slowly (on the fast
    method's clock), where a filter's dynamic errors are smallest; the rig's vertical is the raw devices' measured one.
    ``settings`` are the physics method's (:class:`~imubench.sync.physics.PhysicsSettings`).

    A quantity the recording does not identify to ``tolerance_deg`` (1-sigma, degrees), or a single-axis motion, does not
    stop the calibration: it is listed in the rig's :attr:`~imubench.sync.rig.Rig.weak` with its 1-sigma, which the rig
    keeps (``imubench calibrate`` refuses such a rig unless told to accept it). A field that is not one fixed field, or
    inputs that are wrong, are an error."""

    physics_settings = settings or PhysicsSettings()
    recorded_devices, devices = devices, {}
    fields, norths, diagnostics, ups, tilts, weak = [], [], {}, [], [], []
    for name, recorded in recorded_devices.items():
        if not isinstance(recorded, ImuSeries):
            continue
        m = measure_physics(shifted(reference, time_base(reference)), shifted(recorded, time_base(recorded)), physics_settings,
                            latency_s=(latency_s or {}).get(name))
        wrong = [f for f in m.body_failure + m.field_failure if f.split(":")[0] not in NOT_IDENTIFIED]
        if wrong:
            raise ImubenchError(f"device {name!r}: this recording cannot calibrate a rig: " + "; ".join(wrong)
                                + " (calibrate on an undisturbed recording that turns the rig through every axis)", source=recorded.source)
        weak += weaknesses(m, name, tolerance_deg)
        if m.vertical is not None:
            ups.append(m.up_world)
            tilts.append(max(m.vertical.tilt_sigma_deg))
        devices[name] = RigDevice("raw-imu", recorded.frame, m.q_body, m.body_deg, method="physics", body_definition_deg=m.body_definition_deg)
        diagnostics[name] = {k: m.diagnostics.get(k) for k in ("field_world_uT", "hard_iron_uT", "gyro_bias_rad_s", "gyro_to_mag_frame_deg",
                                                            "gravity_to_vertical_deg", "mag_residual_rms_uT", "gyro_residual_rms_rad_s")}
        diagnostics[name]["flags"] = list(m.flags)
        if m.field_world_uT is not None:
            fields.append(m.field_world_uT)
            norths.append(m.north_deg)
    if not fields:
        raise ImubenchError("a rig calibration needs a raw device with a magnetometer to measure north")
    field = np.mean(fields, axis=0)
    north = float(np.sqrt(np.mean(np.square(norths))) / np.sqrt(len(norths)))
    up = np.mean(ups, axis=0) if ups else np.array([0.0, 0.0, 1.0])
    tilt = float(np.sqrt(np.mean(np.square(tilts))) / np.sqrt(len(tilts))) if tilts else float("nan")
    rig = Rig(reference.parent, reference.child, field, up, north, {}, reference.source, tilt_deg=tilt, weak=tuple(weak))
    for name, recorded in recorded_devices.items():
        if isinstance(recorded, ImuSeries):
            continue
        q_world = rig.q_world(recorded.parent)
        if q_world is None:
            raise ImubenchError(f"device {name!r}: its earth frame {recorded.parent!r} names no convention (enu, ned, nwu), so the "
                                "rig's north cannot place it", source=recorded.source)
        held = Alignment(q_world, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, "rig")
        fit = run_fit(get("fast"), AlignRequest(name, reference, recorded, None, None, held, AlignOptions(hold="world"))).alignment
        q_body, body_deg, n_slow = _body_where_slow(reference, recorded, q_world, fit)
        devices[name] = RigDevice("attitude", recorded.child, q_body if q_body is not None else fit.q_body, body_deg, earth=recorded.parent,
                                  method=f"q_world from the rig; q_body on {n_slow} slow samples" if q_body is not None
                                  else "q_world from the rig; q_body fitted (fast)")
        diagnostics[name] = {"residual_rms_deg": fit.diagnostics.get("residual_rms_deg"), "slow_samples": n_slow,
                             "flags": list(fit.flags) + ([] if q_body is not None else [
                                 f"few_slow_samples: {n_slow} samples under {SLOW_RATE_RAD_S} rad/s, q_body fitted on every sample "
                                 "(it takes up part of the device's dynamic error)"])}
    return dataclasses.replace(rig, devices=devices, diagnostics=diagnostics)


def _fit(request: AlignRequest) -> Fit:
    """Every rotation from the rig; the clock from the raw gyro (physics), or for an attitude-only
    device from its attitudes with both rotations held (the fast method's clock)."""
    rig = request.options.rig
    device = rig.devices[request.name]
    if request.raw is not None and device.kind == "raw-imu":
        return Fit(align_rig(request.reference, request.device, request.raw, rig, request.name, settings_of(request, PhysicsSettings),
                             latency_s=request.latency_s))
    q_world = rig.q_world(request.device.parent)
    if q_world is None:
        raise ImubenchError(f"device {request.name!r}: its earth frame {request.device.parent!r} has no magnetic north to build "
                            "from the rig's field; score it with the fast method", option="method")
    held = Alignment(q_world, device.q_body, 0.0, 0.0, "rig")
    from imubench.sync import fast

    fit = fast.METHOD.fit(dataclasses.replace(request, held=held, options=dataclasses.replace(request.options, hold="both", settings=None)))
    al = fit.alignment
    uncertainty = {**al.uncertainty, "world_deg": rig.north_deg, "body_deg": device.body_deg, "tilt_deg": rig.tilt_deg}
    diagnostics = {**al.diagnostics, "rig": rig.recording, "body_from": f"rig ({device.method})", "clock_from": "attitude (fast, rotations held)"}
    return Fit(dataclasses.replace(al, method="rig", uncertainty=uncertainty, diagnostics=diagnostics))


#: The rig's rotations in :data:`imubench.sync.methods.METHODS`.
METHOD = AlignMethod("rig", "rotations from a rig calibration (a rig file), only the clock from this recording",
                     _fit, needs_rig=True, centred=True, settings_type=PhysicsSettings, threads=True)
