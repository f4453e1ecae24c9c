"""The physics method's settings (seconds, rad/s, microtesla, ppm) and the information floor of its fits."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


#: Below this information per sample (an eigenvalue of the field fit's normal matrix, over the
#: sample count; a direction the data determine has 0.1-2) the data do not count.
WEAK_INFORMATION = 1e-3


@dataclass(frozen=True)
class PhysicsSettings:
    """Settings of the physics method (seconds, rad/s, microtesla, ppm).

    Attributes:
        rate_hz: the uniform grid both angular rates are compared on.
        smooth_s: std of the Gaussian applied to both rates.
        max_interval_s: longest sample interval interpolated across.
        min_overlap: least overlap of the two recordings, as a fraction of the shorter.
        rest_rate_rad_s: below this (smoothed) reference rate the rig is at rest ...
        rest_min_s: ... for at least this long.
        rest_margin_s: trimmed from both ends of a rest before averaging the accelerometer.
        hard_iron_prior_uT: std of the Gaussian prior on each axis of the magnetometer's offset.
        max_samples: at most this many samples in each fit, evenly strided.
        n_windows: windows for the uncertainties (clock windows, jackknife of the rotations).
        drift_resolution_ppm: a drift with a larger uncertainty is not identifiable (held at 0).
        single_axis_spread: below this spread of rotation axes the motion is single-axis.
        saturation_fraction: gyro samples within this fraction of an axis's extreme, where that
            extreme repeats, are taken as saturated and left out.
        iterations: alternations of the clock fit and the Wahba fit.
        misalignment_prior_deg: the stated misalignment of a sensor's axes (RMS per axis pair): a
            direction one sensor alone measures is off by this about each perpendicular axis, a frame
            fitted to many directions by its rotation part (this over sqrt 2). It sets the
            uncertainty of what one sensor alone determines (single-axis motion), and how far the
            magnetometer's frame may turn from the gyro's. The device frame is the gyro's (the
            orthonormal frame nearest its axes, :func:`gyro_frame`): on rotation-rich motion it
            carries no misalignment of its own.
        min_field_spread: below this spread of the field's directions in the device frame (the
            smallest eigenvalue of their scatter; free rotation gives 0.03-0.1, BROAD's slow
            translation 0.000) the magnetometer's own frame is not fitted: the field is seen from
            too few sides to tell its direction from a hard-iron offset.
        frame_agreement_sigmas: the gyro's and the magnetometer's frames (two measurements of
            ``q_body``) that differ by more than this many of their combined 1-sigma fail the
            alignment: one of them (usually the field: a magnet near the path, a hard iron that
            moved) does not measure the rig. They are never averaged then.
        max_field_heading_deg: the field is disturbed where its heading in the reference world
            varies with position (or, without positions, over time) by more than this (95th
            percentile). BROAD: 1.0-1.3 deg undisturbed, 7.2 with a magnet near the path.
        field_smooth_s: the time scale the field's variation over time is judged on.
        rate_span_smooth_s, min_rate_mismatch_rad_s, rate_mismatch_factor: a span at least the first long
            where the reference's rate differs from the gyro's by more than the second and than the third
            times the median difference is not the rig's motion (:func:`reference_rate_spans`: gap-filled
            mocap). BROAD: the median 0.006-0.023 rad/s, none over the limit.
        offset_window_s, max_offset_change_uT: the magnetometer's residual is averaged over windows
            this long; a step between the windows' means beyond the limit (where the two sides of one
            split differ most) is a hard iron that changed (BROAD: 0.7-1.0 uT undisturbed, 3.1 on slow
            translation; the virtual lab's attached 8.4 uT: 7.8).
        max_north_deg: a north (``q_world``'s heading) whose 1-sigma is larger is not identified.
        max_body_deg: a ``q_body`` whose 1-sigma is larger is not identified.
        max_mag_delay_sigma_s, mag_delay_flag_s: the magnetometer's delay against the gyro, beyond the
            declared latency, is measured on rotation-rich motion (:func:`mag_delay`) where its 1-sigma
            is at most the first; more than the second (and 3 sigma) is flagged (``mag_delay``) with the
            move of north it would make, and never applied: a field that varies along the path mimics a
            delay, and the estimator sees the same late samples. Declaring it is the user's choice.
        max_relative_rate_residual: the gyro's motion (RMS of its rates about their mean) that the
            rotation fit may leave unexplained; more is a gross error (quaternion order, conjugation,
            axis swaps: :func:`rate_mismatch`).
    """

    rate_hz: float = 100.0
    smooth_s: float = 0.05
    max_interval_s: float = 0.25
    min_overlap: float = 0.3
    rest_rate_rad_s: float = math.radians(2.0)
    rest_min_s: float = 0.5
    rest_margin_s: float = 0.1
    hard_iron_prior_uT: float = 2.0
    max_samples: int = 20000
    n_windows: int = 10
    drift_resolution_ppm: float = 20.0
    single_axis_spread: float = 0.05
    saturation_fraction: float = 0.002
    iterations: int = 4
    misalignment_prior_deg: float = 0.5
    min_field_spread: float = 0.01
    frame_agreement_sigmas: float = 3.0
    max_field_heading_deg: float = 3.0
    field_smooth_s: float = 1.0
    max_north_deg: float = 2.0
    max_body_deg: float = 2.0
    max_relative_rate_residual: float = 0.3
    max_mag_delay_sigma_s: float = 0.002
    mag_delay_flag_s: float = 0.002
    offset_window_s: float = 5.0
    rate_span_smooth_s: float = 0.1
    min_rate_mismatch_rad_s: float = 0.1
    rate_mismatch_factor: float = 10.0
    max_offset_change_uT: float = 4.0
