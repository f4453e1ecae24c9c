"""One device's clock and frame alignment, and applying it to the device's attitude."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries


@dataclass(frozen=True)
class Alignment:
    """``q_ref(t_ref) = q_world * q_dev(t_dev) * q_body`` with ``t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev``.

    Attributes:
        q_world: ``q_refworld_devearth``, rotates the device's earth-frame coordinates into the
            reference world frame, [w, x, y, z].
        q_body: ``q_dev_refbody``, rotates the reference body's (L-frame) coordinates into the
            device frame, [w, x, y, z].
        offset_s: reference time of device time 0, seconds.
        drift_ppm: the device clock's rate error, parts per million.
        method: how it was found (``"truth"``, ``"fast"``, ``"ga-dtw"``, ...).
        uncertainty: 1-sigma uncertainties (``offset_s``, ``drift_ppm``, ``world_deg``,
            ``body_deg``); NaN where not determined. The offset's is that of the clock line at the
            device's time base (``diagnostics["time_bases_s"]``, a whole second at the start of
            the recording), not extrapolated to device time 0 (far away for epoch timestamps).
        diagnostics: what the method reports about itself (observability, residuals, ...).
        flags: warnings a user must read (single-axis motion, drift not identifiable, ...).
        runtime_s: how long the method took.
        status: ``"ok"``, or ``"failed"`` where the fit did not pass its acceptance test
            (:func:`accept`): a score made with it is not a score.
        failure: why it failed (one line per failed test), empty when ok.
        curves: what the method measured on the way, for figures (``rate_correlation``: the
            offsets tried and the NCC of rate magnitudes that gave the gross clock offset); not
            saved with :meth:`as_dict`.
    """

    q_world: NDArray[np.float64]
    q_body: NDArray[np.float64]
    offset_s: float
    drift_ppm: float
    method: str
    uncertainty: Mapping[str, float] = field(default_factory=dict)
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    flags: tuple[str, ...] = ()
    runtime_s: float = 0.0
    status: str = "ok"
    failure: tuple[str, ...] = ()
    curves: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("q_world", "q_body"):
            object.__setattr__(self, name, rot.normalized(np.asarray(getattr(self, name), dtype=float), source=f"alignment {name}"))
        object.__setattr__(self, "uncertainty", MappingProxyType(dict(self.uncertainty)))
        object.__setattr__(self, "diagnostics", MappingProxyType(dict(self.diagnostics)))

    def reference_time(self, t_dev_s: ArrayLike) -> NDArray[np.float64]:
        """Device timestamps mapped onto the reference clock, seconds."""
        return self.offset_s + (1.0 + self.drift_ppm * 1e-6) * np.asarray(t_dev_s, dtype=float)

    def apply(self, device: AttitudeSeries, reference: AttitudeSeries) -> AttitudeSeries:
        """``device`` (``q_devearth_dev`` on its clock) as ``reference``'s frames on the reference clock (without a
        stated covariance: :func:`imubench.pipeline.score.nees_at` takes it from the recorded device)."""
        q = rot.multiply(rot.multiply(self.q_world, device.q_wxyz), self.q_body)
        return AttitudeSeries(
            self.reference_time(device.t_s),
            q,
            parent=reference.parent,
            child=reference.child,
            source=device.source,
            clock=reference.clock,
            gap_t_s=self.reference_time(device.gap_t_s) if len(device.gap_t_s) else (),
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "status": self.status,
            "failure": list(self.failure),
            "q_world_wxyz": self.q_world.tolist(),
            "q_body_wxyz": self.q_body.tolist(),
            "clock": {"offset_s": self.offset_s, "drift_ppm": self.drift_ppm},
            "uncertainty": dict(self.uncertainty),
            "observable": bool(self.diagnostics.get("observable", True)),
            "flags": list(self.flags),
            "diagnostics": dict(self.diagnostics),
            "runtime_s": self.runtime_s,
        }

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], source: str = "") -> Alignment:
        """An alignment saved by :meth:`as_dict` (an alignment file); a failed one is refused."""
        if isinstance(doc, Mapping) and doc.get("status", "ok") != "ok":
            raise ImubenchError(f"the saved alignment failed ({'; '.join(map(str, doc.get('failure', [])))}): it cannot be reused",
                                source=source or None)
        try:
            return cls(
                np.asarray(doc["q_world_wxyz"], dtype=float),
                np.asarray(doc["q_body_wxyz"], dtype=float),
                float(doc["clock"]["offset_s"]),
                float(doc["clock"]["drift_ppm"]),
                str(doc.get("method", "saved")),
                uncertainty=doc.get("uncertainty", {}),
                diagnostics=doc.get("diagnostics", {}),
                flags=tuple(doc.get("flags", ())),
            )
        except (KeyError, TypeError, ValueError) as err:
            raise ImubenchError(f"not a saved alignment (q_world_wxyz, q_body_wxyz, clock.offset_s, clock.drift_ppm): {err}", source=source or None) from None


#: A pair within this angle of the fit is an inlier (``diagnostics["inlier_fraction"]``), degrees.
INLIER_DEG = 20.0


@dataclass(frozen=True)
class Acceptance:
    """What a fit must show to be accepted (:func:`accept`). What good fits and a device from another recording
    give for each figure: docs/results.md's acceptance table (``python bench/acceptance_margins.py``).

    Attributes:
        min_peak_correlation: the rate magnitudes' normalised cross-correlation at the clock's peak.
        max_offset_sigma_s: the spread of the clock windows' offsets (1-sigma, seconds) beyond
            which they do not agree on one clock, plus half the device's median sample interval.
        max_residual_deg: the RMS angle between reference and aligned device beyond which no
            pair of rotations explains the device (a fitted method only; with both rotations held
            the residual is the device's own error).
        min_inlier_fraction: the share of pairs within :data:`INLIER_DEG` of the fit (fitted methods).
        max_gyro_residual_rad_s: the RMS rate residual of a gyro fit (physics, rig) beyond which the
            gyro does not measure the reference's motion (saturated, another recording).
        max_score_sigma_deg: an absolute alignment's (physics, a rig) stated uncertainty carried through the score: a
            total RMSE whose 1-sigma from it exceeds this (degrees) is no score of the device (:mod:`imubench.pipeline.score_sigma`).
        max_claim_deg: without an alignment (method ``none``: the files say they are aligned), the scored pairs as given may differ by this
            much RMS more than the rotations that align them best leave, and those leave this much at most (degrees);
            beyond, the claim is wrong (a quaternion order, a conjugation, another recording). BROAD's own alignment:
            0.1-1.0 deg more with good filters, 9 deg with the WB-3 EKF diverging on a fast translation; mistakes 87-164 deg.
        claim_flag_deg: ... and beyond this the difference is said (flag ``claim_differs``), the score kept.
    """

    min_peak_correlation: float = 0.7
    max_offset_sigma_s: float = 0.010
    max_residual_deg: float = 30.0
    min_inlier_fraction: float = 0.5
    max_gyro_residual_rad_s: float = 0.5
    max_score_sigma_deg: float = 0.5
    max_claim_deg: float = 30.0
    claim_flag_deg: float = 5.0


def accept(al: Alignment, device_interval_s: float, *, rotations_fitted: bool, settings: Acceptance = Acceptance()) -> Alignment:
    """``al`` with ``status`` ``"failed"`` and the reasons if it fails a test of ``settings``
    (a test whose figure the method does not report is skipped); ``device_interval_s`` is the
    device's median sample interval, seconds."""
    reasons = []
    d, u = al.diagnostics, al.uncertainty
    peak = d.get("peak_correlation")
    if peak is not None and np.isfinite(peak) and peak < settings.min_peak_correlation:
        reasons.append(f"peak_correlation: the rate magnitudes of device and reference correlate at {peak:.2f} at best "
                       f"(at least {settings.min_peak_correlation} expected; about 0.9-1 in a good fit): is the device from this recording?")
    sigma = u.get("offset_s")
    limit = settings.max_offset_sigma_s + 0.5 * device_interval_s
    if sigma is not None and np.isfinite(sigma) and sigma > limit:
        reasons.append(f"clock: the clock windows disagree by +-{sigma * 1e3:.1f} ms (at most {limit * 1e3:.1f} ms expected): "
                       "no one clock line fits the recording")
    if rotations_fitted:
        res = d.get("residual_rms_deg")
        if res is not None and np.isfinite(res) and res > settings.max_residual_deg:
            reasons.append(f"residual: after the fit the attitudes still differ by {res:.1f} deg RMS (at most "
                           f"{settings.max_residual_deg:g} expected): no pair of rotations explains the device")
        inliers = d.get("inlier_fraction")
        if inliers is not None and np.isfinite(inliers) and inliers < settings.min_inlier_fraction:
            reasons.append(f"inliers: only {inliers:.0%} of the samples lie within {INLIER_DEG:g} deg of the fit "
                           f"(at least {settings.min_inlier_fraction:.0%} expected)")
    gyro = d.get("gyro_residual_rms_rad_s")
    if gyro is not None and np.isfinite(gyro) and gyro > settings.max_gyro_residual_rad_s:
        reasons.append(f"gyro_residual: the gyro differs from the reference's rates by {gyro:.2f} rad/s RMS after the fit (at most "
                       f"{settings.max_gyro_residual_rad_s:g} expected): saturated, or not this recording's motion")
    if not reasons:
        return al
    return replace(al, status="failed", failure=tuple(reasons) + al.failure)


def alignment_from_truth(truth: Mapping[str, Any], device: str, earth_frame: str) -> Alignment:
    """The true alignment of ``device`` in a synthetic recording's ``truth.json`` document.

    ``earth_frame`` is the parent frame of the device attitude being aligned: a raw-IMU
    device's attitude comes from an estimator whose earth frame (``vqf_enu``, ``nwu``, ...)
    fixes ``q_world`` through the recorded magnetic north. An earth frame without a known
    convention (a 6D filter's arbitrary heading) has no true ``q_world``.
    """
    devices = truth.get("devices", {})
    if device not in devices:
        raise ImubenchError(f"the truth has no device {device!r}: it has {sorted(devices)}")
    d = devices[device]
    convention = earth.convention_of(earth_frame)
    frames = truth.get("earth_frames_wxyz", {})
    if convention is None or convention not in frames:
        raise ImubenchError(
            f"device {device!r}: its earth frame {earth_frame!r} is not one of {list(earth.CONVENTIONS)} (or *_enu, ...), "
            "so the truth cannot place it: use a magnetometer-aided estimator, or estimate the alignment"
        )
    return Alignment(np.asarray(frames[convention]), np.asarray(d["q_body_wxyz"]), float(d["offset_s"]), float(d["drift_ppm"]), "truth")
