"""q_world from the vertical and the field in the estimator's earth convention; for a frame without north, its heading fitted."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.resample import slerp_or_nan
from imubench.core.series import AttitudeSeries
from imubench.sync.physics.clock import GyroClock
from imubench.sync.physics.settings import PhysicsSettings

FloatArray = NDArray[np.float64]


def heading_fit(reference: AttitudeSeries, device: AttitudeSeries, q_body: FloatArray, offset: float, drift: float,
                 q_tilt: FloatArray, max_interval_s: float) -> FloatArray:
    """The rotation about the reference vertical that best maps ``q_tilt q_dev q_body`` onto ``q_ref`` (a
    6D estimator's arbitrary heading): the average of the residuals, reduced to its twist about z."""
    q_ref = slerp_or_nan(reference, offset + (1.0 + drift * 1e-6) * device.t_s, max_interval_s)
    ok = np.isfinite(q_ref).all(axis=1)
    if ok.sum() < 10:
        raise ImubenchError("fewer than 10 device samples overlap the reference once synchronised", source=device.source)
    c = rot.multiply(q_ref[ok], rot.conjugate(rot.multiply(rot.multiply(q_tilt, device.q_wxyz[ok]), q_body)))
    mean = rot.mean_rotation(c)
    twist = np.array([mean[0], 0.0, 0.0, mean[3]])
    return rot.multiply(twist / np.linalg.norm(twist), q_tilt)


def world_for(device: AttitudeSeries, field_world: FloatArray | None, up_world: FloatArray, reference: AttitudeSeries,
               q_body: FloatArray, clock: GyroClock, settings: PhysicsSettings, source: str) -> tuple[FloatArray, str | None]:
    """``q_world`` in the convention of ``device.parent`` from the vertical and the field; for a frame
    without one (a 6D estimator), its heading fitted to the attitudes, and the flag that says so."""
    convention = earth.convention_of(device.parent)
    if convention is not None:
        if field_world is None:
            raise ImubenchError(f"the estimator's earth frame {device.parent!r} is magnetic ({convention}), but the raw data have "
                                "no magnetometer to find north with", source=source)
        return earth.q_world_earth_from(convention, field_world, up_world), None
    q_world = heading_fit(reference, device, q_body, clock.offset_s, clock.drift_ppm, np.array([1.0, 0, 0, 0]), settings.max_interval_s)
    return q_world, (f"heading_fitted: the earth frame {device.parent!r} has no magnetic north, so its heading angle is "
                     "fitted to the attitudes (it absorbs the mean heading error); its tilt is from physics")
