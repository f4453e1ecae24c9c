"""The physics alignment of a device and its entry in the method registry."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core.errors import ImubenchError
from imubench.core.latency import SensorLatency
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.alignment import Alignment
from imubench.sync.methods import AlignMethod, AlignRequest, Fit, settings_of
from imubench.sync.physics.clock import curves
from imubench.sync.physics.heading import world_for
from imubench.sync.physics.measure import measure_physics
from imubench.sync.physics.settings import PhysicsSettings

FloatArray = NDArray[np.float64]


def same_samples(device: AttitudeSeries, imu: ImuSeries) -> None:
    if len(imu.t_s) != len(device.t_s) or not np.allclose(imu.t_s, device.t_s, rtol=0, atol=1e-9):
        raise ImubenchError("the estimator output and its raw data must share their samples (same clock, same stamps)", source=device.source)


def signed(q: FloatArray) -> FloatArray:
    return q if q[0] >= 0 else -q


def align_physics(
    reference: AttitudeSeries,
    device: AttitudeSeries,
    imu: ImuSeries,
    settings: PhysicsSettings = PhysicsSettings(),
    *,
    latency_s: SensorLatency | Mapping[str, Any] | float | None = None,
) -> Alignment:
    """Clock, ``q_world`` and ``q_body`` of ``device`` (``q_devearth_dev``, an estimator's output on the
    raw data ``imu``: same clock, same sensor frame) against ``reference`` (``q_refworld_refbody``,
    z-up world), from ``imu`` and ``reference`` alone (see the module's description).

    ``latency_s`` is the device's declared sensor latency (:func:`~imubench.core.latency.parse_latency`);
    without it the gyro's delay goes into the clock offset, and the result says so. ``q_world`` is
    built in the earth convention that ``device.parent`` names (``*_enu``, ``*_ned``, ``*_nwu``); a frame
    without one (a 6D estimator) gets its heading fitted to the attitudes.
    """
    start = time.perf_counter()
    same_samples(device, imu)
    m = measure_physics(reference, imu, settings, latency_s=latency_s)
    needs_north = earth.convention_of(device.parent) is not None
    if m.clock.failure:  # a gross error in the inputs: what builds on the rates says nothing more
        failure = m.clock.failure
    else:
        failure = m.body_failure + (m.field_failure if needs_north else ())
        if failure:  # what this recording does not identify: the rig's rotations do (calibrate a rig, then score with it)
            failure += (RIG_ADVICE,)
    q_world, flag = world_for(device, m.field_world_uT, m.up_world, reference, m.q_body, m.clock, settings, imu.source)
    c = m.clock
    return Alignment(
        signed(q_world), signed(m.q_body), c.offset_s, c.drift_ppm, "physics",
        uncertainty={"offset_s": c.offset_sigma_s, "drift_ppm": c.drift_sigma_ppm, "world_deg": float("nan") if flag else m.north_deg,
                     "body_deg": m.body_deg, "body_definition_deg": m.body_definition_deg,
                     "tilt_deg": max(m.vertical.tilt_sigma_deg) if m.vertical is not None else float("nan")},
        diagnostics={**m.diagnostics, "earth_convention": earth.convention_of(device.parent) or ""},
        flags=m.flags + ((flag,) if flag else ()),
        runtime_s=time.perf_counter() - start,
        status="failed" if failure else "ok",
        failure=failure,
        curves=curves(c),
    )


#: What a failed physics alignment tells the user to do.
RIG_ADVICE = ("fix: calibrate the rig on an undisturbed, rotation-rich recording of the same sensors (imubench calibrate), "
              "then score this one with that rig: the rotations come from the rig, only the clock from here")


def fit_request(request: AlignRequest) -> Fit:
    """Physics on one device: its raw sensors against the reference, its declared latency taken out."""
    return Fit(align_physics(request.reference, request.device, request.raw, settings_of(request, PhysicsSettings),
                             latency_s=request.latency_s))


#: Physics in :data:`imubench.sync.methods.METHODS`.
METHOD = AlignMethod("physics", "clock and frames from the raw sensors, nothing from the estimator's output (docs/sync.md)",
                     fit_request, fits_part=True, needs_raw=True, centred=True, settings_type=PhysicsSettings,
                     threads=True)
