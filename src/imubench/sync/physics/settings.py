"""The physics method's settings (seconds, rad/s, microtesla, ppm)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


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
        n_windows: windows for the clock's uncertainty (each window's own offset) and the vertical's jackknife.
        jackknife_windows: windows of the delete-one jackknifes of q_body, north and the magnetometer's frame (a jackknife
            of a few windows is itself noisy: BROAD 02's north 0.16-0.43 deg with 5-10 windows, 0.35-0.40 with 20-40).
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
        max_field_heading_deg: the field is disturbed where its heading in the reference world, smoothed over
            ``field_smooth_s``, varies over time or with position by more than this (95th percentile): BROAD 2.4-2.9 deg
            undisturbed (16's fast translation 2.5), 7.0 with a magnet near the path (30); the virtual lab's B 0.3-0.5,
            magnet 4.9-7.3 (5 seeds). Unsmoothed, a fast hand's lagging magnetometer errs in step with where it is
            (16: 8.3 deg); smoothed over a second, a magnet passed quickly fades (the virtual lab's 2.1).
            Over this limit the field is disturbed whatever repeats (a magnet passed where the device seldom returns, or
            in too few visits to tell from noise); under it, the test at revisited positions decides (``max_room_field_deg``).
        max_room_field_deg, room_field_sigmas, revisit_radius_m, revisit_apart_s, min_revisited: the field's disturbance as a
            statistic (:func:`~imubench.sync.physics.disturbance.room_fixed_variation`). Where the device returns within
            ``revisit_radius_m`` of where it was at least ``revisit_apart_s`` earlier or later, the field's heading deviation
            is compared between the two visits: a field fixed in the room (a magnet, iron near the path) repeats there,
            while what the magnetometer's noise and the trial's motion give (a magnetometer that lags the reference, a
            vibrating hand, the reference's noise) does not, so their covariance is the square of the room-fixed part and
            its spread over the recording's windows (a delete-one jackknife) is what noise and motion give. Disturbed:
            that part's RMS over ``max_room_field_deg`` and ``room_field_sigmas`` of its 1-sigma above 0. BROAD undisturbed
            0.00-0.70 deg (16's fast translation 0.70, z 8.9: the room's own small gradient), 30's magnet 2.17 (z 4.4); the
            virtual lab's B, ``magnet`` and the other failure modes: bench/results/failure_modes.md (a magnet in too few
            visits to tell from noise is caught by its 95th percentile: ``max_field_heading_deg``). It runs where at least
            ``min_revisited`` of the moving samples have such a revisit.
        field_smooth_s: the time scale the field's variation over time and with position is judged on.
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
        min_information: the floor below which a direction of a fit is not fitted but held at its prior (the offset
            at zero, the world level): a per-sample eigenvalue of the fit's normal matrix in its own units, 0 to 1 (2 for
            the field): the share of a unit change along that direction that no other parameter can mimic. The field
            and the magnetometer's offset (:func:`~imubench.sync.physics.field.fit_field`): BROAD's rotation trials
            0.09-0.14, its translation trials 0.003-0.036, the virtual lab's trial B 0.10-0.11, ``lowrot`` 0.001; the
            world's tilt against the accelerometer's frame and bias (:func:`~imubench.sync.physics.vertical.measure_vertical`):
            BROAD's rotation trials 0.07-0.36, translation 0.010-0.019, trial B 0.20-0.42. A systematic error of the
            residual's size (a field that varies along the path, a gain the model leaves out) moves a direction seen
            this weakly by more than the prior allows.
        world_tilt_prior_deg: the reference world's tilt from level before the recording says otherwise (1-sigma about
            each horizontal axis): a mocap world set on the floor is level to a fraction of a degree, one set by a
            stick's first pose may be 1-2 degrees off. A tilt the recording does not identify is held at level with
            this 1-sigma.
        clock_correlation_s: the span over which the gyro fit's residuals are taken as correlated when the clock's
            1-sigma is computed (the bandwidth of its Newey-West sandwich, :func:`~imubench.sync.physics.clock.clock_sigmas`):
            the residual of a smoothed reference rate and a gyro bias that walks repeat over a fraction of a second.
            Over the virtual lab's trials 0.25-1 s give 1-sigmas within 15 % of each other.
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
    jackknife_windows: int = 20
    drift_resolution_ppm: float = 20.0
    single_axis_spread: float = 0.05
    saturation_fraction: float = 0.002
    iterations: int = 4
    misalignment_prior_deg: float = 0.5
    min_field_spread: float = 0.01
    frame_agreement_sigmas: float = 3.0
    max_field_heading_deg: float = 4.0
    field_smooth_s: float = 0.2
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
    min_information: float = 0.05
    world_tilt_prior_deg: float = 1.0
    clock_correlation_s: float = 0.5
    max_room_field_deg: float = 1.0
    room_field_sigmas: float = 3.0
    revisit_radius_m: float = 0.03
    revisit_apart_s: float = 3.0
    min_revisited: float = 0.3
