"""What the raw sensors and the reference say, whatever estimator runs on the data: the clock, q_body, the vertical,
the field, and each one's 1-sigma with what the others leave uncertain carried into it (north's from the field fit, the
world's tilt, q_body and the clock)."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.wahba import nearest_rotation
from imubench.sync.physics.body import body_model_error_deg, jackknife_body, pin_about_axis
from imubench.sync.physics.clock import GyroClock, clock_diagnostics, gyro_clock
from imubench.sync.physics.disturbance import field_check_of
from imubench.sync.physics.field import (
    field_spread,
    fit_field,
    heading_deg,
    jackknife_heading,
    jackknife_mag_frame,
    mag_delay,
    mag_pairs,
    window_moments,
)
from imubench.sync.physics.settings import PhysicsSettings
from imubench.sync.physics.vertical import Vertical, gravity_at_rest, measure_vertical, rests_of, tilt_of

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Measurement:
    """What the raw sensors and the reference say, whatever estimator runs on the data.

    Attributes:
        clock: the gyro clock (:class:`GyroClock`).
        q_body: ``q_dev_refbody``.
        body_deg: its 1-sigma uncertainty, degrees.
        field_world_uT: the magnetic field in the reference world (None without a magnetometer).
        north_deg: 1-sigma of its heading, degrees (NaN without a magnetometer).
        up_world: the vertical (up) in the reference world, measured by the accelerometer (:attr:`vertical`).
        single_axis: whether the motion turns about one axis.
        flags, diagnostics: as an :class:`Alignment`'s.
        runtime_s: how long it took.
        body_failure: why ``q_body`` is not identified by this recording (empty when it is): a
            score with it is not a score.
        field_failure: why the field (north, and so a magnetic ``q_world``) is not identified or
            not to be trusted (empty when it is); an estimator without north does not need it.
        field_spans_s: reference-time spans where the field is disturbed (:attr:`FieldCheck.spans_s`).
        body_definition_deg: how far another definition of the device frame may lie from the gyro's, degrees: the
            largest disagreement measured between the gyro's frame and another sensor's (the accelerometer's tilt
            at rest, ``gravity_to_vertical_deg``; the magnetometer's frame, ``gyro_to_mag_frame_deg``). An alignment
            that fits an estimator's attitudes (a dataset's, the fast method) defines ``q_body`` by what the filter
            sees, whose tilt is the accelerometer's (bench/results/body_definition.md measures it). NaN where
            neither is measured.
        vertical: the measured vertical (:class:`~imubench.sync.physics.vertical.Vertical`), with its tilt's 1-sigma.
    """

    clock: GyroClock
    q_body: FloatArray
    body_deg: float
    field_world_uT: FloatArray | None
    north_deg: float
    up_world: FloatArray
    single_axis: bool
    flags: tuple[str, ...]
    diagnostics: Mapping[str, Any]
    runtime_s: float
    body_failure: tuple[str, ...] = ()
    field_failure: tuple[str, ...] = ()
    field_spans_s: tuple[tuple[float, float], ...] = ()
    body_definition_deg: float = float("nan")
    vertical: Vertical | None = None


def measure_physics(reference: AttitudeSeries, imu: ImuSeries, settings: PhysicsSettings = PhysicsSettings(), *,
                    latency_s: Mapping[str, Any] | None = None, clock: GyroClock | None = None) -> Measurement:
    """The clock, ``q_body`` (``q_dev_refbody``), the vertical and the field in the reference world (``q_refworld_refbody``
    is the reference) from the raw data ``imu`` alone (see the package's description); ``clock``: the gyro clock of these
    two with ``latency_s``, where it is fitted already."""
    start = time.perf_counter()
    s = settings
    clock = clock if clock is not None else gyro_clock(reference, imu, s, latency_s=latency_s)
    fit, lat, flags = clock.fit, clock.latency_s, list(clock.flags)
    tr, wr = clock.rates.tr, clock.rates.wr

    # q_body: from the rates; about a single motion axis, from gravity at rest
    vals, vecs = np.linalg.eigh(fit.w_ref.T @ fit.w_ref)
    spread = float(np.sqrt(max(vals[1], 0.0) / max(vals[2], 1e-300)))
    axis_ref = vecs[:, 2]
    single_axis = spread < s.single_axis_spread
    rests = rests_of(tr, wr, s)
    acc_dirs, up_ref = gravity_at_rest(reference, imu, rests, fit.offset_s, fit.drift_ppm, lat.acc_s)
    r_body = fit.r_body if single_axis else nearest_rotation(fit.m_gyro)  # gyro_frame of the clock's pairs
    if single_axis and not len(acc_dirs):
        raise ImubenchError("a single-axis motion without a rest period: gravity cannot pin q_body about the motion axis "
                            "(record the rig at rest, or calibrate a rig on a free-rotation recording and score with it)", source=imu.source, option="rig")
    if single_axis:  # first with the world's +z for up, then (below) with the measured up
        r_body = pin_about_axis(r_body, axis_ref, acc_dirs, up_ref)
    # the vertical: the accelerometer in the reference world (a world's tilt told from the accelerometer's bias by rotation)
    vertical = measure_vertical(reference, imu, tr, wr, fit.offset_s, fit.drift_ppm, r_body, fit.bias, lat.acc_s, lat.gyr_s, s)
    up = vertical.up_world
    # the measured up in the L-frame at each rest (up_ref is the world's +z there)
    tilted = len(acc_dirs) and not np.allclose(up, [0.0, 0.0, 1.0], atol=1e-12)
    up_rests = gravity_at_rest(reference, imu, rests, fit.offset_s, fit.drift_ppm, lat.acc_s, world=up)[1] if tilted else up_ref
    if single_axis:
        r_body = pin_about_axis(fit.r_body, axis_ref, acc_dirs, up_rests)
        flags.append("single_axis: q_body about the motion axis from gravity at rest")
    elif not len(acc_dirs):
        flags.append("no_rest: no rest period to check gravity against the reference vertical")
    flags += _vertical_flags(vertical, s)
    gravity_world = None
    if len(acc_dirs):
        # the accelerometer's gravity at rest against the measured vertical, through the reference attitude and q_body
        up_dev = up_rests @ r_body.T
        gravity_err = np.degrees(np.arccos(np.clip(np.sum(up_dev * acc_dirs, axis=1), -1, 1)))
        gravity_world = float(np.sqrt(np.mean(gravity_err**2)))
        if gravity_world > 2.0:
            flags.append(f"gravity_off_vertical: the accelerometer at rest is {gravity_world:.1f} deg from the measured vertical "
                         "(a wrong q_body, or an accelerometer that does not measure the rig)")
    noise_sigma = math.hypot(jackknife_body(fit, s, axis_ref if single_axis else None), body_model_error_deg(fit, s.n_windows, s.rest_rate_rad_s))
    # and the sensors' misalignment: about a single axis, the gyro's axis (2 angles) and gravity about it
    body_sigma = math.sqrt(noise_sigma**2 + 3 * s.misalignment_prior_deg**2) if single_axis else noise_sigma

    diagnostics: dict[str, Any] = {}
    q_body = rot.from_matrix(r_body)
    body_failure: list[str] = list(clock.failure)
    field = None
    if imu.mag_uT is not None:
        field = _measure_field(reference, imu, clock, r_body, body_sigma, vertical, single_axis, s)
        flags += field.flags
        diagnostics.update(field.diagnostics)
    # how far another sensor puts the device frame from the gyro's (an alignment that fits a filter's attitudes lands there)
    spreads = [x for x in (gravity_world, diagnostics.get("gyro_to_mag_frame_deg")) if x is not None]
    body_definition = max(spreads) if spreads else float("nan")
    if not (body_sigma <= s.max_body_deg):
        body_failure.append(f"body_not_identified: q_body's 1-sigma is {body_sigma:.1f} deg (at most {s.max_body_deg:g}): the recording "
                            "turns too little about some axis to measure the sensor's frame")
    diagnostics.update({
        "observable": True,
        "axis_spread": spread,
        "rotation_excitation_rad_s": np.sqrt(np.maximum(vals, 0.0) / max(len(fit.w_ref), 1)).tolist(),  # RMS rate about each principal axis
        "motion_axis_refbody": axis_ref.tolist(),
        "single_axis": single_axis,
        **clock_diagnostics(clock, latency_s is not None, s, reference),
        "gyro_bias_rad_s": fit.bias.tolist(),
        "gyro_residual_rms_rad_s": fit.residual_rad_s,
        "rests": len(acc_dirs),
        "gravity_to_vertical_deg": gravity_world,
        "vertical": vertical.as_dict(),
        "body_from": "gyro+gravity" if single_axis else "gyro",
    })
    return Measurement(clock, q_body, body_sigma, field.field_world_uT if field else None, field.north_deg if field else float("nan"), up,
                       single_axis, tuple(flags), diagnostics, time.perf_counter() - start, tuple(body_failure),
                       field.failure if field else (), field.spans_s if field else (), body_definition, vertical)


def _vertical_flags(vertical: Vertical, settings: PhysicsSettings) -> list[str]:
    """What the measured vertical says: a world tilted beyond its 1-sigma, or a tilt the recording cannot measure."""
    out = []
    tilt = np.hypot(*vertical.tilt_deg)
    sigma = float(np.hypot(*vertical.tilt_sigma_deg))
    if vertical.identified == 2 and tilt > 3.0 * sigma and tilt > 0.1:
        out.append(f"world_tilted: the reference world's +z is {tilt:.2f} +- {sigma:.2f} deg from the vertical the accelerometer "
                   "measures; q_world and north are built on the measured vertical")
    if vertical.identified < 2:
        out.append(f"tilt_not_identified: the recording turns too little to tell the reference world's tilt from the accelerometer's "
                   f"bias and frame (information {min(vertical.information):.3f} below {settings.min_information:g}); held level with "
                   f"a 1-sigma of {settings.world_tilt_prior_deg:g} deg (world_tilt_prior_deg)")
    return out


@dataclass(frozen=True)
class _Field:
    """The field block of :func:`measure_physics`."""

    field_world_uT: FloatArray
    north_deg: float
    failure: tuple[str, ...]
    spans_s: tuple[tuple[float, float], ...]
    flags: tuple[str, ...]
    diagnostics: dict[str, Any]


def _measure_field(reference: AttitudeSeries, imu: ImuSeries, clock: GyroClock, r_body: FloatArray, body_sigma: float,
                   vertical: Vertical, single_axis: bool, s: PhysicsSettings) -> _Field:
    """The field in the reference world and north's 1-sigma: the fit's (its noise, the offset's prior where the data do not
    see it, a window jackknife), the magnetometer's misalignment where its frame is not fitted, and what the measured
    vertical, q_body and the clock leave uncertain, carried into north by refitting the field with each moved by its 1-sigma."""
    fit, lat = clock.fit, clock.latency_s
    flags: list[str] = []
    failure: list[str] = []
    diagnostics: dict[str, Any] = {}
    up = vertical.up_world
    t_mag, m_dev, r_ref_t, tau = mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat.mag_s, s)
    spread_field = field_spread(m_dev)
    own = not single_axis and spread_field >= s.min_field_spread
    m_world, hard_iron, cov, b_mag, mag_res, eig = fit_field(m_dev, r_ref_t, r_body, s, own_frame=own)
    mag_res = float(np.sqrt(np.mean(np.sum(mag_res**2, axis=1))))
    north = heading_deg(m_world, up)
    horiz = math.hypot(m_world[0], m_world[1])
    heading_var = (m_world[1] ** 2 * cov[0, 0] + m_world[0] ** 2 * cov[1, 1] - 2 * m_world[0] * m_world[1] * cov[0, 1]) / horiz**4
    windows = window_moments(t_mag, m_dev, r_ref_t, r_body, s.jackknife_windows)  # both jackknifes' moments, taken once
    heading_jk = jackknife_heading(windows, s, own_frame=own)
    fit_sigma = math.hypot(math.degrees(math.sqrt(max(heading_var, 0.0))), heading_jk)
    if own:  # the magnetometer's frame checks the gyro's: a failure where they disagree, never averaged
        q_gyro, q_mag = rot.from_matrix(r_body), rot.from_matrix(b_mag)
        mag_sigma = math.sqrt(jackknife_mag_frame(windows, b_mag, s) ** 2 + 3 * s.misalignment_prior_deg**2 / 2)
        between = float(np.degrees(rot.angle_between(q_gyro, q_mag)))
        allowed = s.frame_agreement_sigmas * math.hypot(body_sigma, mag_sigma)
        diagnostics.update({"gyro_to_mag_frame_deg": between, "gyro_frame_deg": body_sigma, "mag_frame_deg": mag_sigma,
                            "gyro_to_mag_frame_allowed_deg": allowed})
        if between > allowed:
            failure.append(
                f"frames_disagree: the gyro's and the magnetometer's frames differ by {between:.1f} deg (at most {allowed:.1f} "
                "expected from their uncertainties): the magnetometer does not measure a fixed field in the rig's frames (a magnet "
                "or iron near the path, a hard iron that moved); q_body is the gyro's, and north cannot be trusted")
        frame_sigma = 0.0
    else:  # no second sensor sees the magnetometer's frame: its misalignment about the vertical is the stated prior
        frame_sigma = s.misalignment_prior_deg
    carried = _carried_into_north(reference, imu, clock, r_body, body_sigma, vertical, own, north, s)
    world_sigma = math.sqrt(fit_sigma**2 + frame_sigma**2 + sum(v**2 for v in carried.values()))
    check = field_check_of(m_dev, r_ref_t, tau, reference, r_body, s)
    failure += check.reasons(s)
    if not (world_sigma <= s.max_north_deg):
        failure.append(
            f"north_not_identified: north's 1-sigma is {world_sigma:.1f} deg (at most {s.max_north_deg:g}): the field is seen from "
            f"too few sides (spread {spread_field:.3f}) to tell it from the magnetometer's offset")
    diagnostics.update({
        "field_world_uT": m_world.tolist(),
        "field_heading_deg": north,
        "field_dip_deg": earth.dip_deg(m_world, up),
        "field_strength_uT": float(np.linalg.norm(m_world)),
        "field_direction_spread": spread_field,
        "field_information": float(eig[0]),
        **check.as_dict(),
        "hard_iron_uT": hard_iron.tolist(),
        "hard_iron_prior_uT": s.hard_iron_prior_uT,
        "mag_residual_rms_uT": mag_res,
        "mag_frame_fitted": own,
        "north_sigma_parts_deg": {"field_fit": fit_sigma, "mag_frame_prior": frame_sigma, **carried},
    })
    if own:  # the magnetometer's own delay against the gyro: said, not applied (a field that varies along the path mimics it)
        delay_s, delay_sigma_s, delayed_north = mag_delay(reference, imu, fit, lat.mag_s, r_body, s)
        identified = delay_sigma_s <= s.max_mag_delay_sigma_s
        north_shift = (delayed_north - math.degrees(math.atan2(m_world[1], m_world[0])) + 180.0) % 360.0 - 180.0
        diagnostics.update({"mag_delay_s": delay_s if identified else None, "mag_delay_sigma_s": delay_sigma_s,
                            "north_shift_with_mag_delay_deg": north_shift if identified else None})
        if identified and abs(delay_s) > max(3.0 * delay_sigma_s, s.mag_delay_flag_s):
            flags.append(f"mag_delay: the magnetometer's samples lag the gyro's by {delay_s * 1e3:.1f} +- {delay_sigma_s * 1e3:.1f} ms "
                         f"beyond the declared latency; declared (latency_s.mag), north would move by {north_shift:+.2f} deg")
    weak = int(np.sum(eig < s.min_information))
    if weak:  # directions of (field, offset) the data do not see: the prior decided them
        flags.append(f"field_axis_unobservable: {weak} direction(s) of the field cannot be told from a magnetometer offset (the "
                     f"magnetometer turns too little: information {eig[0]:.3f} below {s.min_information:g}); the offset there is held "
                     f"at its prior, 0 +- {s.hard_iron_prior_uT:g} uT; a rig calibration on a free-rotation recording fixes it")
    if failure:
        flags.append("magnetic_field_unusable: " + failure[0].split(":")[0] + (" (" + ", ".join(f.split(":")[0] for f in failure[1:]) + ")"
                                                                              if len(failure) > 1 else ""))
    return _Field(m_world, world_sigma, tuple(failure), check.spans_s, tuple(flags), diagnostics)


def _carried_into_north(reference: AttitudeSeries, imu: ImuSeries, clock: GyroClock, r_body: FloatArray, body_sigma: float,
                        vertical: Vertical, own: bool, north: float, s: PhysicsSettings) -> dict[str, float]:
    """How far north moves (degrees, the larger of the two signs) when the measured vertical (about each horizontal
    axis), q_body (about each axis, by a third of its 1-sigma's square each) and the clock offset each move by their
    1-sigma and the field is fitted again: their uncertainty carried into north's."""
    fit, lat = clock.fit, clock.latency_s
    light = replace(s, max_samples=min(s.max_samples, 4000))
    _, m_dev, r_ref_t, _ = mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat.mag_s, light)
    field = fit_field(m_dev, r_ref_t, r_body, light, own_frame=own)[0]
    base = heading_deg(field, vertical.up_world)

    def moved(value: float) -> float:
        return abs((value - base + 180.0) % 360.0 - 180.0)

    out: dict[str, float] = {}
    tilt = np.radians(vertical.tilt_sigma_deg)
    out["vertical"] = math.hypot(*(max(moved(heading_deg(field, tilt_of(vertical.up_world, sign * tilt[k] * np.eye(2)[k])))
                                       for sign in (1.0, -1.0)) for k in range(2)))
    if np.isfinite(body_sigma) and body_sigma > 0:
        step = math.radians(body_sigma) / math.sqrt(3.0)
        parts = []
        for axis in np.eye(3):
            parts.append(max(moved(heading_deg(fit_field(m_dev, r_ref_t, rot.to_matrix(rot.from_rotvec(sign * step * axis)) @ r_body, light,
                                                         own_frame=own)[0], vertical.up_world)) for sign in (1.0, -1.0)))
        out["q_body"] = float(np.sqrt(np.sum(np.square(parts))))
    if np.isfinite(clock.offset_sigma_s) and clock.offset_sigma_s > 0:
        shifts = []
        for sign in (1.0, -1.0):
            _, m2, r2, _ = mag_pairs(reference, imu, fit.offset_s + sign * clock.offset_sigma_s, fit.drift_ppm, lat.mag_s, light)
            shifts.append(moved(heading_deg(fit_field(m2, r2, r_body, light, own_frame=own)[0], vertical.up_world)))
        out["clock"] = max(shifts)
    return out
