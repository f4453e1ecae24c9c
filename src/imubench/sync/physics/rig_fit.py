"""A device aligned by a rig: every rotation from the rig calibration, only the clock from this recording."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.alignment import Alignment
from imubench.sync.physics.clock import clock_diagnostics, curves, gyro_clock
from imubench.sync.physics.disturbance import field_check
from imubench.sync.physics.heading import world_for
from imubench.sync.physics.method import same_samples, signed
from imubench.sync.physics.settings import PhysicsSettings
from imubench.sync.rig import Rig

FloatArray = NDArray[np.float64]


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
    recording: the raw gyro ``imu`` against ``reference``, the declared latency taken out."""
    start = time.perf_counter()
    same_samples(device, imu)
    clock = gyro_clock(reference, imu, settings, latency_s=latency_s)
    d = rig.devices[name]
    q_world, flag = world_for(device, rig.field_world_uT, rig.up_world, reference, d.q_body, clock, settings, imu.source)
    flags = clock.flags + ((flag,) if flag else ())
    diagnostics = {**clock_diagnostics(clock, latency_s is not None, settings, reference), "observable": True, "rig": rig.recording,
                   "earth_convention": earth.convention_of(device.parent) or "", "body_from": f"rig ({d.method})"}
    if imu.mag_uT is not None:  # the rig's rotations need no field; a disturbed one is still said
        check = field_check(reference, imu, clock, rot.to_matrix(d.q_body), settings)
        diagnostics.update(check.as_dict())
        flags += tuple(f"{reason} (the estimator's magnetometer is disturbed; the rig's rotations are not)" for reason in check.reasons(settings))
    return Alignment(
        signed(q_world), signed(d.q_body), clock.offset_s, clock.drift_ppm, "rig",
        uncertainty={"offset_s": clock.offset_sigma_s, "drift_ppm": clock.drift_sigma_ppm, "world_deg": float("nan") if flag else rig.north_deg,
                     "body_deg": d.body_deg, "body_definition_deg": d.body_definition_deg},
        diagnostics=diagnostics,
        flags=flags,
        runtime_s=time.perf_counter() - start,
        status="failed" if clock.failure else "ok",
        failure=clock.failure,
        curves=curves(clock),
    )
