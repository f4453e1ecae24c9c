"""What the raw sensors and the reference say, whatever estimator runs on the data: the clock, q_body, the field."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.wahba import nearest_rotation
from imubench.sync.physics.body import jackknife_body, pin_about_axis
from imubench.sync.physics.clock import GyroClock, clock_diagnostics, gyro_clock
from imubench.sync.physics.disturbance import field_check_of
from imubench.sync.physics.field import field_spread, fit_field, jackknife_heading, jackknife_mag_frame, mag_delay, mag_pairs
from imubench.sync.physics.settings import WEAK_INFORMATION, PhysicsSettings
from imubench.sync.physics.vertical import gravity_at_rest, rests_of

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
        up_world: the vertical in the reference world (its +z).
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


def measure_physics(reference: AttitudeSeries, imu: ImuSeries, settings: PhysicsSettings = PhysicsSettings(), *,
                    latency_s: Mapping[str, Any] | None = None) -> Measurement:
    """The clock, ``q_body`` (``q_dev_refbody``) and the field in the reference world (``q_refworld_refbody``
    is the reference) from the raw data ``imu`` alone (see the module's description)."""
    start = time.perf_counter()
    s = settings
    clock = gyro_clock(reference, imu, s, latency_s=latency_s)
    fit, lat, flags = clock.fit, clock.latency_s, list(clock.flags)
    tr, wr = clock.rates.tr, clock.rates.wr

    # q_body: from the rates; about a single motion axis, from gravity at rest
    vals, vecs = np.linalg.eigh(fit.w_ref.T @ fit.w_ref)
    spread = float(np.sqrt(max(vals[1], 0.0) / max(vals[2], 1e-300)))
    axis_ref = vecs[:, 2]
    single_axis = spread < s.single_axis_spread
    rests = rests_of(tr, wr, s)
    acc_dirs, up_ref = gravity_at_rest(reference, imu, rests, fit.offset_s, fit.drift_ppm, lat["acc"])
    r_body = fit.r_body if single_axis else nearest_rotation(fit.m_gyro)  # gyro_frame of the clock's pairs
    if single_axis:
        if not len(acc_dirs):
            raise ImubenchError("a single-axis motion without a rest period: gravity cannot pin q_body about the motion axis "
                                "(record the rig at rest, or calibrate it on a free-rotation recording: --rig)", source=imu.source)
        r_body = pin_about_axis(r_body, axis_ref, acc_dirs, up_ref)
        flags.append("single_axis: q_body about the motion axis from gravity at rest")
    elif not len(acc_dirs):
        flags.append("no_rest: no rest period to check gravity against the reference vertical")
    gravity_world = None
    if len(acc_dirs):
        # the accelerometer's gravity in the reference world, through the reference attitude and q_body
        up_dev = up_ref @ r_body.T
        gravity_err = np.degrees(np.arccos(np.clip(np.sum(up_dev * acc_dirs, axis=1), -1, 1)))
        gravity_world = float(np.sqrt(np.mean(gravity_err**2)))
        if gravity_world > 2.0:
            flags.append(f"gravity_off_vertical: the accelerometer at rest is {gravity_world:.1f} deg from the reference vertical "
                         "(a tilted reference world, or a wrong q_body)")
    noise_sigma = jackknife_body(fit, s, axis_ref if single_axis else None)
    # and the sensors' misalignment: about a single axis, the gyro's axis (2 angles) and gravity about it
    body_sigma = math.sqrt(noise_sigma**2 + 3 * s.misalignment_prior_deg**2) if single_axis else noise_sigma

    # the field in the reference world, from the magnetometer
    diagnostics: dict[str, Any] = {}
    world_sigma = float("nan")
    m_world = None
    q_gyro = rot.from_matrix(r_body)
    q_body = q_gyro
    body_failure: list[str] = list(clock.failure)
    field_failure: list[str] = []
    field_spans: tuple[tuple[float, float], ...] = ()
    if imu.mag_uT is not None:
        t_mag, m_dev, r_ref_t, tau = mag_pairs(reference, imu, fit.offset_s, fit.drift_ppm, lat["mag"], s)
        spread_field = field_spread(m_dev)
        own = not single_axis and spread_field >= s.min_field_spread
        m_world, hard_iron, cov, b_mag, mag_res, eig = fit_field(m_dev, r_ref_t, r_body, s, own_frame=own)
        mag_res = float(np.sqrt(np.mean(np.sum(mag_res**2, axis=1))))
        horiz = math.hypot(m_world[0], m_world[1])
        heading_var = (m_world[1] ** 2 * cov[0, 0] + m_world[0] ** 2 * cov[1, 1] - 2 * m_world[0] * m_world[1] * cov[0, 1]) / horiz**4
        heading_jk = jackknife_heading(t_mag, m_dev, r_ref_t, r_body, s, own_frame=own)
        if single_axis:  # no second sensor sees these directions: the misalignment is the stated prior
            # north: the magnetometer's frame about the vertical, and q_body's error carried into it
            world_sigma = math.sqrt(math.degrees(math.sqrt(max(heading_var, 0.0))) ** 2 + heading_jk**2 + s.misalignment_prior_deg**2)
        elif own:  # the magnetometer's frame checks the gyro's: a failure where they disagree, never averaged
            q_mag = rot.from_matrix(b_mag)
            mag_sigma = math.sqrt(jackknife_mag_frame(t_mag, m_dev, r_ref_t, r_body, b_mag, s) ** 2 + 3 * s.misalignment_prior_deg**2 / 2)
            between = float(np.degrees(rot.angle_between(q_gyro, q_mag)))
            allowed = s.frame_agreement_sigmas * math.hypot(body_sigma, mag_sigma)
            diagnostics.update({"gyro_to_mag_frame_deg": between, "gyro_frame_deg": body_sigma, "mag_frame_deg": mag_sigma,
                                "gyro_to_mag_frame_allowed_deg": allowed})
            if between > allowed:
                field_failure.append(
                    f"frames_disagree: the gyro's and the magnetometer's frames differ by {between:.1f} deg (at most {allowed:.1f} "
                    "expected from their uncertainties): the magnetometer does not measure a fixed field in the rig's frames (a magnet "
                    "or iron near the path, a hard iron that moved); q_body is the gyro's, and north cannot be trusted")
            world_sigma = math.sqrt(math.degrees(math.sqrt(max(heading_var, 0.0))) ** 2 + heading_jk**2)
        else:  # the field seen from too few sides to fit the magnetometer's own frame
            world_sigma = math.sqrt(math.degrees(math.sqrt(max(heading_var, 0.0))) ** 2 + heading_jk**2 + s.misalignment_prior_deg**2)
        check = field_check_of(m_dev, r_ref_t, tau, reference, rot.to_matrix(q_body), s)
        field_spans = check.spans_s
        field_failure += check.reasons(s)
        if not (world_sigma <= s.max_north_deg):
            field_failure.append(
                f"north_not_identified: north's 1-sigma is {world_sigma:.1f} deg (at most {s.max_north_deg:g}): the field is seen from "
                f"too few sides (spread {spread_field:.3f}) to tell it from the magnetometer's offset")
        diagnostics.update({
            "field_world_uT": m_world.tolist(),
            "field_heading_deg": math.degrees(math.atan2(m_world[1], m_world[0])),
            "field_dip_deg": math.degrees(math.atan2(-m_world[2], horiz)),
            "field_strength_uT": float(np.linalg.norm(m_world)),
            "field_direction_spread": spread_field,
            **check.as_dict(),
            "hard_iron_uT": hard_iron.tolist(),
            "hard_iron_prior_uT": s.hard_iron_prior_uT,
            "mag_residual_rms_uT": mag_res,
            "mag_frame_fitted": own,
        })
        if own:  # the magnetometer's own delay against the gyro: said, not applied (a field that varies along the path mimics it)
            delay_s, delay_sigma_s, delayed_north = mag_delay(reference, imu, fit, lat["mag"], r_body, s)
            identified = delay_sigma_s <= s.max_mag_delay_sigma_s
            north_shift = (delayed_north - diagnostics["field_heading_deg"] + 180.0) % 360.0 - 180.0
            diagnostics.update({"mag_delay_s": delay_s if identified else None, "mag_delay_sigma_s": delay_sigma_s,
                                "north_shift_with_mag_delay_deg": north_shift if identified else None})
            if identified and abs(delay_s) > max(3.0 * delay_sigma_s, s.mag_delay_flag_s):
                flags.append(f"mag_delay: the magnetometer's samples lag the gyro's by {delay_s * 1e3:.1f} +- {delay_sigma_s * 1e3:.1f} ms "
                             f"beyond the declared latency; declared (latency_s.mag), north would move by {north_shift:+.2f} deg")
        if eig[0] < WEAK_INFORMATION:  # one direction of (field, offset) is not seen: the prior decided it
            flags.append("field_axis_unobservable: single-axis motion cannot tell the field along the motion axis from a "
                         "magnetometer offset along it (the prior decides); a rig calibration on a free-rotation recording fixes it")
        if field_failure:
            flags.append("magnetic_field_unusable: " + field_failure[0].split(":")[0] + (" (" + ", ".join(f.split(":")[0] for f in field_failure[1:]) + ")"
                                                                                        if len(field_failure) > 1 else ""))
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
        "body_from": "gyro+gravity" if single_axis else "gyro",
    })
    return Measurement(clock, q_body, body_sigma, m_world, world_sigma, np.array([0.0, 0.0, 1.0]), single_axis, tuple(flags),
                       diagnostics, time.perf_counter() - start, tuple(body_failure), tuple(field_failure), field_spans, body_definition)
