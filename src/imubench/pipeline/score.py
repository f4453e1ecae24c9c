"""Score device attitudes against a reference attitude (pure numpy; no printing, no I/O).

``score()`` takes a reference ``AttitudeSeries`` ``q_ab`` (e.g. Vicon world <- L-frame)
and device ``AttitudeSeries``, either already expressed in the same frames and on the same
clock (``align="none"``: the recordings were synchronised and aligned before) or each with
an :class:`~imubench.sync.Alignment` (found by any method of :mod:`imubench.pipeline.evaluation`),
resamples each device onto the reference timestamps by SLERP, and computes :mod:`imubench.measures.metrics` over
the reference samples chosen by a mask. The result serialises to the JSON documented in
``docs/results.md``, and keeps the scored samples themselves for tables and figures.

:func:`imubench.pipeline.evaluation.evaluate` is the whole path (estimate, align, score) that the CLI, the
paper report and the batch runner call; ``score()`` is its last step.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.resample import slerp
from imubench.core.series import AttitudeSeries
from imubench.core.threads import in_threads, worth_threads
from imubench.measures.metrics import AttitudeErrors, attitude_errors, broad_errors_rad
from imubench.measures.over_time import DEFAULT_WINDOWS, Thresholds, in_motion
from imubench.sync import Alignment

#: Version of the JSON result layout; bumped on any incompatible change.
SCHEMA_VERSION = 1

#: Default longest device sample interval that is still interpolated across, seconds.
DEFAULT_MAX_INTERVAL_S = 0.5

@dataclass(frozen=True)
class FromStart:
    """A time given as seconds after the reference's first sample (a mask ``+10:+60``), for recordings on an
    epoch clock (bags, TUM) whose absolute stamps nobody types."""

    seconds: float


MaskSpec = str | Sequence[tuple[float | FromStart, float | FromStart]] | None


def select_mask(reference: AttitudeSeries, mask: MaskSpec) -> tuple[NDArray[np.bool_], str | None]:
    """Boolean mask over ``reference`` samples and its description.

    ``mask`` is ``None`` (every sample), the name of one of ``reference.masks`` (e.g.
    BROAD's ``"movement"``), or a sequence of ``(start_s, end_s)`` intervals on the
    reference clock (inclusive), each end a time or a :class:`FromStart`.
    """
    if mask is None:
        return np.ones(len(reference), dtype=bool), None
    if isinstance(mask, str):
        if mask not in reference.masks:
            raise ImubenchError(
                f"the reference has no mask {mask!r}; its masks are {sorted(reference.masks)}"
                " (or give time intervals START:END[,START:END...] in seconds)",
                source=reference.source,
            )
        return np.asarray(reference.masks[mask]), mask
    sel = np.zeros(len(reference), dtype=bool)
    parts = []
    def text(v: float | FromStart) -> str:
        return f"+{v.seconds:g}" if isinstance(v, FromStart) else f"{float(v):.10g}"

    for (start, end), (a, b) in zip(mask, resolve_intervals(reference, mask)):
        if not b > a:
            raise ImubenchError(f"a mask interval must end after it starts, got {text(start)}:{text(end)}")
        sel |= (reference.t_s >= a) & (reference.t_s <= b)
        parts.append(f"{text(start)}:{text(end)}")
    return sel, ",".join(parts)


def resolve_intervals(reference: AttitudeSeries, intervals: Sequence[tuple[float | FromStart, float | FromStart]]) -> list[tuple[float, float]]:
    """``intervals`` as times on the reference clock (a :class:`FromStart` counts from its first sample), seconds."""
    t0 = float(reference.t_s[0])
    return [tuple(t0 + v.seconds if isinstance(v, FromStart) else float(v) for v in iv) for iv in intervals]


@dataclass(frozen=True)
class ScoredSamples:
    """The samples a device was scored on: reference times and both attitudes there.

    Attributes:
        t_s: reference-clock times of the scored reference samples, seconds (T,).
        q_ref_wxyz: the reference ``q_ab`` at ``t_s`` (T, 4).
        q_dev_wxyz: the aligned device ``q_ab`` (same frames a <- b), SLERPed onto ``t_s`` (T, 4).
        nees: the NEES of the device's stated attitude covariance at each (T,) (:func:`nees_at`), or None.
    """

    t_s: NDArray[np.float64]
    q_ref_wxyz: NDArray[np.float64]
    q_dev_wxyz: NDArray[np.float64]
    nees: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class AbsoluteScore:
    """Beside a fitted alignment: the same device scored with an alignment that takes nothing from its output (physics,
    or a rig), and how much the fit absorbed; or why there is none (JSON ``absolute``).

    Attributes:
        method: the absolute alignment's method (``physics``, ``rig``), or None for an attitude-only device without a rig.
        errors: its errors, or None where there is none.
        absorbed_mean_error_deg: the angle of the mean rotation between the fitted and the absolute aligned attitudes.
        absorbed_total_deg: the absolute total RMSE less the fitted one, degrees.
        alignment: the absolute alignment.
        unavailable: why there is no absolute score, or None.
        per_sample_deg: the absolute score's scored reference times (seconds) and BROAD's total, heading and inclination
            errors there (degrees), each (T,): what the samples file holds of it (:func:`per_sample_errors`), or None.
    """

    method: str | None
    errors: AttitudeErrors | None = None
    absorbed_mean_error_deg: float | None = None
    absorbed_total_deg: float | None = None
    alignment: Alignment | None = None
    unavailable: str | None = None
    per_sample_deg: tuple[NDArray[np.float64], ...] | None = field(default=None, repr=False)

    def as_dict(self) -> dict[str, object]:
        if self.errors is None or self.alignment is None:
            return {"method": self.method, "unavailable": self.unavailable}
        return {"method": self.method, **self.errors.as_dict(), "absorbed_mean_error_deg": self.absorbed_mean_error_deg,
                "absorbed_total_deg": self.absorbed_total_deg, "alignment": self.alignment.as_dict()}


@dataclass(frozen=True)
class CrossValidation:
    """With ``fit_on``: the reference intervals the alignment was fitted on (seconds) and the errors inside them
    (in-sample) and outside (held out) (JSON ``cross_validation``)."""

    fit_on_s: tuple[tuple[float, float], ...]
    in_sample: AttitudeErrors
    held_out: AttitudeErrors

    def as_dict(self) -> dict[str, object]:
        return {"fit_on_s": [list(iv) for iv in self.fit_on_s], "in_sample": self.in_sample.as_dict(), "held_out": self.held_out.as_dict()}


@dataclass(frozen=True)
class ScoreSigma:
    """The total RMSE's 1-sigma from an alignment's stated uncertainty (:func:`imubench.pipeline.score_sigma.score_sigma`).

    Attributes:
        total_deg: the shares added in quadrature, degrees.
        parts_deg: each stated quantity's share (``offset_s``, ``drift_ppm``, ``world_deg``, ``tilt_deg``, ``body_deg``), degrees.
        sigmas: each quantity's 1-sigma as stated (in its unit: seconds, ppm, degrees).
    """

    total_deg: float
    parts_deg: Mapping[str, float]
    sigmas: Mapping[str, float]

    @classmethod
    def of(cls, parts: Mapping[str, float], sigmas: Mapping[str, float]) -> ScoreSigma:
        """The 1-sigma of these shares (degrees of total RMSE), added in quadrature, and the quantities' own 1-sigmas."""
        return cls(float(np.sqrt(sum(v**2 for v in parts.values()))), MappingProxyType(dict(parts)), MappingProxyType(dict(sigmas)))

    def largest(self) -> str:
        """The quantity with the largest share."""
        return max(self.parts_deg, key=lambda k: self.parts_deg[k])

    def with_part(self, key: str, share_deg: float, sigma: float) -> ScoreSigma:
        """This 1-sigma with one more share (``key``'s, in degrees of total RMSE; its own 1-sigma ``sigma``), in quadrature."""
        return ScoreSigma.of({**self.parts_deg, key: share_deg}, {**self.sigmas, key: sigma})

    def as_dict(self) -> dict[str, object]:
        return {"total_deg": self.total_deg, "parts_deg": dict(self.parts_deg), "sigmas": dict(self.sigmas)}


@dataclass(frozen=True)
class TruthError:
    """For a synthetic recording: how far an alignment is from the true one (JSON ``truth_error``).

    Attributes:
        world_deg: the angle between the fitted and the true ``q_world``.
        north_deg, tilt_deg: that rotation split into a turn about the vertical (signed) and a tilt of the vertical,
            in the device's earth convention (NaN where its frame names none).
        body_deg: the angle between the fitted and the true ``q_body``.
        offset_ms: the clock offset less the true one, milliseconds.
        drift_ppm: the drift less the true one.
    """

    world_deg: float
    north_deg: float
    tilt_deg: float
    body_deg: float
    offset_ms: float
    drift_ppm: float

    @classmethod
    def between(cls, alignment: Alignment, truth: Alignment, parent: str) -> TruthError:
        """``alignment`` against ``truth``, both of a device whose earth frame is ``parent``."""
        convention = earth.convention_of(parent)
        north, tilt = earth.heading_and_tilt_deg(alignment.q_world, truth.q_world, convention) if convention else (float("nan"),) * 2
        return cls(float(np.degrees(rot.angle_between(alignment.q_world, truth.q_world))), north, tilt,
                   float(np.degrees(rot.angle_between(alignment.q_body, truth.q_body))),
                   (alignment.offset_s - truth.offset_s) * 1e3, alignment.drift_ppm - truth.drift_ppm)

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class DeviceScore:
    """One device's score.

    Attributes:
        source: the device file or stream.
        parent, child: the device's frames as recorded (before any alignment).
        errors: the metrics over the scored samples.
        n_outside_overlap: masked reference samples outside the device's time span.
        n_in_device_gaps: masked reference samples inside a device gap or an interval longer
            than the interpolation limit.
        alignment: the alignment applied before scoring (None for ``align="none"``).
        true_errors: for a synthetic recording, the errors with the true alignment and clock.
        truth_error: for a synthetic recording, how far the alignment is from the truth
            (:class:`TruthError`).
        cross_validation: with ``fit_on``, the fit interval and the in-sample and held-out errors.
        absolute: beside a fitted alignment (fast, GA+DTW): the same device scored with an alignment
            that takes nothing from its output (physics, or a rig), and how much the fit absorbed
            (see :func:`imubench.pipeline.evaluation.evaluate`); or why there is none.
        attitude: the device attitude as scored, before alignment (``q_devearth_dev`` on the
            device clock: a raw device's estimator output). Not in the JSON.
        samples: the scored samples (:class:`ScoredSamples`). Not in the JSON.
        true_samples: for a synthetic recording, the samples scored with the true alignment. Not in the JSON.
        true_alignment: for a synthetic recording, the true alignment. Not in the JSON.
        details: the alignment method's own full result (e.g. GA+DTW's warp path), or None. Not in the JSON.
        frame_conversion: with ``align="none"``, the earth-convention conversion applied (JSON
            ``frames.converted``), or the assumption made where a frame names no convention, or None.
        score_sigma: with an absolute alignment (physics, a rig), the total RMSE's 1-sigma from the alignment's stated
            uncertainty (:class:`ScoreSigma`: JSON ``score_sigma``), or None.
        estimator: the estimator that computed the attitude from the device's raw sensors, or None for a device that
            brought its own attitude (JSON: the result's ``provenance.estimator``).
    """

    source: str
    parent: str
    child: str
    errors: AttitudeErrors
    n_outside_overlap: int
    n_in_device_gaps: int
    alignment: Alignment | None = None
    true_errors: AttitudeErrors | None = None
    truth_error: TruthError | None = None
    cross_validation: CrossValidation | None = None
    absolute: AbsoluteScore | None = None
    attitude: AttitudeSeries | None = field(default=None, repr=False, compare=False)
    samples: ScoredSamples | None = field(default=None, repr=False, compare=False)
    true_samples: ScoredSamples | None = field(default=None, repr=False, compare=False)
    true_alignment: Alignment | None = field(default=None, repr=False, compare=False)
    details: Any = field(default=None, repr=False, compare=False)
    frame_conversion: str | None = None
    score_sigma: ScoreSigma | None = None
    estimator: str | None = None

    @property
    def status(self) -> str:
        """``"ok"``, or ``"failed"`` when the alignment failed its acceptance test: the errors are then
        no score of the device (the JSON keeps them only under ``unreliable``)."""
        return "failed" if self.alignment is not None and self.alignment.status != "ok" else "ok"

    def offset_at_start(self) -> tuple[float, float] | None:
        """The device's first stamp (seconds, device clock) and the clock offset there, ``t_ref - t_dev`` (seconds):
        the offset a reader expects on an epoch clock (a bag, TUM), where ``alignment.offset_s`` is at ``t_dev = 0``
        in 1970 and carries the drift over fifty years. None without an alignment or the device's attitude."""
        if self.alignment is None or self.attitude is None or not len(self.attitude.t_s):
            return None
        t0 = float(self.attitude.t_s[0])
        return t0, self.alignment.offset_s + self.alignment.drift_ppm * 1e-6 * t0

    def as_dict(self) -> dict[str, object]:
        extra: dict[str, object] = {}
        errors = self.errors.as_dict()
        if self.status != "ok":
            extra["unreliable"] = errors
            errors = {k: (None if k != "n_samples" else v) for k, v in errors.items()}
        if self.true_errors is not None:
            extra["true_errors"] = self.true_errors.as_dict()
        if self.truth_error is not None:
            extra["truth_error"] = self.truth_error.as_dict()
        if self.cross_validation is not None:
            extra["cross_validation"] = self.cross_validation.as_dict()
        if self.absolute is not None:
            extra["absolute"] = self.absolute.as_dict()
        if self.score_sigma is not None:
            extra["score_sigma"] = self.score_sigma.as_dict()
        at_start = self.offset_at_start()
        if at_start is not None:
            extra["clock_at_start"] = {"t_dev_s": at_start[0], "offset_s": at_start[1]}
        return {
            "status": self.status,
            **errors,
            "source": self.source,
            "frames": {"parent": self.parent, "child": self.child,
                       **({"converted": self.frame_conversion} if self.frame_conversion else {})},
            "n_outside_overlap": self.n_outside_overlap,
            "n_in_device_gaps": self.n_in_device_gaps,
            "alignment": self.alignment.as_dict() if self.alignment is not None else None,
            **extra,
        }


@dataclass(frozen=True)
class ScoreResult:
    """The result of :func:`score`; ``as_dict()`` is the documented JSON. ``reference`` is the
    whole reference attitude the devices were scored against (not in the JSON); ``health`` the
    data-health findings of every stream (:class:`imubench.health.Finding`, JSON ``data_health``);
    ``provenance`` what made it (:func:`imubench.pipeline.evaluation.evaluate` fills it: version, estimator,
    method, settings, input files)."""

    reference_source: str
    reference_parent: str
    reference_child: str
    n_reference: int
    n_reference_gaps: int
    align: str
    mask: str | None
    n_masked: int
    devices: Mapping[str, DeviceScore]
    attribution: tuple[str, ...] = ()
    reference: AttitudeSeries | None = field(default=None, repr=False, compare=False)
    health: tuple[Any, ...] = ()
    selected: NDArray[np.bool_] | None = field(default=None, repr=False, compare=False)
    provenance: Mapping[str, Any] | None = None
    moving: NDArray[np.bool_] | None = field(default=None, repr=False, compare=False)  # per reference sample (in_motion)

    def as_dict(self) -> dict[str, object]:
        return {
            "schema_version": SCHEMA_VERSION,
            "reference": {
                "source": self.reference_source,
                "frames": {"parent": self.reference_parent, "child": self.reference_child},
                "n_samples": self.n_reference,
                "n_gaps": self.n_reference_gaps,
            },
            "align": self.align,
            "mask": self.mask,
            "n_masked_samples": self.n_masked,
            "devices": {name: d.as_dict() for name, d in self.devices.items()},
            "data_health": [f.as_dict() for f in self.health],
            "data_attribution": list(self.attribution),
            **({"provenance": dict(self.provenance)} if self.provenance is not None else {}),
        }


#: The columns of :func:`per_sample_errors`.
SAMPLE_COLUMNS = ("device", "t_s", "in_mask", "scored", "moving", "roll_err_deg", "pitch_err_deg", "yaw_err_deg", "total_err_deg",
                  "heading_err_deg", "inclination_err_deg")
#: Beside a fitted score, the absolute one's errors at each sample (empty where it did not score the sample, or has none).
ABSOLUTE_COLUMNS = ("absolute_total_err_deg", "absolute_heading_err_deg", "absolute_inclination_err_deg")


def per_sample_errors(result: ScoreResult) -> dict[str, NDArray[Any]]:
    """Every device's error at every reference sample, as columns (:data:`SAMPLE_COLUMNS`): ``t_s`` on the
    reference clock; ``in_mask``: the sample is selected by the mask; ``scored``: the device covers it
    (inside its span, not in a gap), else the errors are NaN; ``moving``: the reference turns faster than 0.1 rad/s
    there (:func:`imubench.measures.over_time.in_motion`); roll, pitch and yaw the ZYX Euler errors
    (NaN where a single-axis alignment leaves them undefined), total, heading and inclination BROAD's,
    degrees; where a device carries an absolute score beside its fitted one, that score's total, heading and
    inclination too (:data:`ABSOLUTE_COLUMNS`, NaN where it did not score the sample). A device whose alignment failed is
    left out (it has no score)."""
    from imubench.measures.metrics import broad_errors_rad, euler_errors_deg

    if result.reference is None or result.selected is None or result.moving is None:
        raise ImubenchError("the result keeps no reference samples (it was not made by score())")
    t, moving = result.reference.t_s, result.moving
    cols: dict[str, list[NDArray[Any]]] = {c: [] for c in SAMPLE_COLUMNS}
    absolute = any(d.absolute is not None and d.absolute.per_sample_deg is not None for d in result.devices.values())
    if absolute:
        cols.update({c: [] for c in ABSOLUTE_COLUMNS})
    for name, dev in result.devices.items():
        if dev.status != "ok" or dev.samples is None:
            continue
        n = len(t)
        scored = np.isin(t, dev.samples.t_s) & result.selected
        idx = np.flatnonzero(scored)
        err = {c: np.full(n, np.nan) for c in SAMPLE_COLUMNS[5:]}
        eul = euler_errors_deg(dev.samples.q_ref_wxyz, dev.samples.q_dev_wxyz)
        broad = broad_errors_rad(dev.samples.q_ref_wxyz, dev.samples.q_dev_wxyz)
        defined = not np.isnan(dev.errors.rms_roll_deg)
        for j, c in enumerate(("roll_err_deg", "pitch_err_deg", "yaw_err_deg")):
            err[c][idx] = eul[:, j] if defined else np.nan
        for c, v in (("total_err_deg", broad.total), ("heading_err_deg", broad.heading), ("inclination_err_deg", broad.inclination)):
            err[c][idx] = np.degrees(v)
        cols["device"].append(np.full(n, name, dtype=object))
        cols["t_s"].append(t)
        cols["in_mask"].append(result.selected.astype(np.int8))
        cols["scored"].append(scored.astype(np.int8))
        cols["moving"].append(moving.astype(np.int8))
        for c in SAMPLE_COLUMNS[5:]:
            cols[c].append(err[c])
        if absolute:
            own = {c: np.full(n, np.nan) for c in ABSOLUTE_COLUMNS}
            if dev.absolute is not None and dev.absolute.per_sample_deg is not None:  # at reference samples the mask selected
                t_abs, *values = dev.absolute.per_sample_deg
                for c, v in zip(ABSOLUTE_COLUMNS, values):
                    own[c][np.searchsorted(t, t_abs)] = v
            for c in ABSOLUTE_COLUMNS:
                cols[c].append(own[c])
    if not cols["t_s"]:
        raise ImubenchError("no device has a score to export (every alignment failed)")
    return {c: np.concatenate(v) for c, v in cols.items()}


def per_axis_undefined(errors: AttitudeErrors) -> AttitudeErrors:
    """The errors with roll, pitch and yaw marked undefined (NaN; null in the JSON): an alignment that
    splits one rotation arbitrarily between ``q_world`` and ``q_body`` (single-axis motion) fixes the
    total but not how it divides among the Euler angles."""
    nan = float("nan")
    return dataclasses.replace(errors, rms_roll_deg=nan, rms_pitch_deg=nan, rms_yaw_deg=nan)


#: Samples of covariance a NEES is computed over at a time (:func:`nees_at`): its memory, not the recording's.
NEES_CHUNK = 1 << 16


def nees_at(recorded: AttitudeSeries, alignment: Alignment | None, samples: ScoredSamples) -> NDArray[np.float64] | None:
    """The NEES of ``recorded``'s stated covariance at each scored sample (None if it states none): its covariance
    linearly between the two recorded samples around each scored time (on the reference clock through ``alignment``),
    in the device's frame (the reference's body-frame error ``d`` is ``R(q_body) d`` there), :data:`NEES_CHUNK`
    samples at a time."""
    from imubench.core.resample import bracket
    from imubench.measures.metrics import quadratic_form, symmetric_entries

    cov = recorded.cov_rad2
    if cov is None:
        return None
    t_dev = recorded.t_s if alignment is None else alignment.reference_time(recorded.t_s)
    if len(t_dev) < 2:
        idx, frac = np.zeros(len(samples.t_s), dtype=np.intp), np.zeros(len(samples.t_s))
    else:
        idx, frac = bracket(t_dev, samples.t_s)
    nxt = np.minimum(idx + 1, len(t_dev) - 1)
    r = np.eye(3) if alignment is None else rot.to_matrix(alignment.q_body)
    out = np.empty(len(samples.t_s))
    for a in range(0, len(out), NEES_CHUNK):
        sl = slice(a, a + NEES_CHUNK)
        f = frac[sl, None]
        d = rot.to_rotvec(rot.multiply(rot.conjugate(samples.q_ref_wxyz[sl]), samples.q_dev_wxyz[sl])) @ r.T
        out[sl] = quadratic_form(d, (1.0 - f) * symmetric_entries(cov[idx[sl]]) + f * symmetric_entries(cov[nxt[sl]]))
    return out


def _errors(ref: AttitudeSeries, device: AttitudeSeries, name: str, max_interval_s: float,
            windows: tuple[str, ...] = DEFAULT_WINDOWS, moving: NDArray[np.bool_] | None = None,
            recorded: AttitudeSeries | None = None, alignment: Alignment | None = None,
            whole: AttitudeSeries | None = None, thresholds: Thresholds = Thresholds()) -> tuple[AttitudeErrors, int, int, ScoredSamples]:
    """``device`` (in the reference's frames and clock) scored on ``ref``'s samples; with the ``recorded`` device and its
    ``alignment``, the NEES of its stated covariance too. ``whole``, the reference before a mask chose ``ref``'s samples:
    the settling is of every sample the device covers there, so that its convergence counts from the device's first output
    (a mask of movement would hide a filter's start-up)."""
    try:
        res = slerp(device, ref.t_s, max_interval_s=max_interval_s)
    except ImubenchError as err:
        raise ImubenchError(
            f"device {name!r} cannot be scored: {err.message}; reference spans "
            f"[{ref.t_s[0]:.6g}, {ref.t_s[-1]:.6g}] s, device [{device.t_s[0]:.6g}, {device.t_s[-1]:.6g}] s",
            source=device.source,
        ) from None
    samples = ScoredSamples(ref.t_s[res.keep], ref.q_wxyz[res.keep], res.series.q_wxyz)
    if recorded is not None and recorded.cov_rad2 is not None:
        samples = dataclasses.replace(samples, nees=nees_at(recorded, alignment, samples))
    errors = attitude_errors(samples.q_ref_wxyz, samples.q_dev_wxyz, t_s=samples.t_s, windows=windows,
                             moving=moving[res.keep] if moving is not None else None, nees_values=samples.nees, thresholds=thresholds)
    if whole is not None:
        covered = slerp(device, whole.t_s, max_interval_s=max_interval_s)
        total = np.degrees(broad_errors_rad(whole.q_wxyz[covered.keep], covered.series.q_wxyz).total)
        errors = dataclasses.replace(errors, settling=thresholds.settling(whole.t_s[covered.keep], total))
    return errors, res.n_outside, res.n_in_gaps, samples


def _same_earth(device: AttitudeSeries, reference: AttitudeSeries) -> tuple[AttitudeSeries, str | None]:
    """``device`` in the reference's earth convention when both declare one (``enu``, ``ned``, ``nwu``, or
    ``*_enu`` ...) and they differ: the same up and north, other axes; and what was done, or None."""
    ours, theirs = earth.convention_of(device.parent), earth.convention_of(reference.parent)
    if (ours is None or theirs is None) and device.parent != reference.parent:  # nothing says how the two relate: said, not hidden
        missing = " and ".join(f"{which} {frame!r}" for which, frame, c in (("the device's", device.parent, ours),
                                                                            ("the reference's", reference.parent, theirs)) if c is None)
        return device, (f"assumed: the device's earth frame {device.parent!r} is the reference's world {reference.parent!r} "
                        f"({missing} names no convention: enu, ned, nwu); if they differ, so does the score (declare the "
                        "frames, or align them: the method fast or physics)")
    if ours is None or theirs is None or ours == theirs:
        return device, None
    converted = device.in_convention(theirs, parent=reference.parent)
    angle = float(np.degrees(rot.angle(earth.q_between(theirs, ours))))
    return converted, f"{device.parent} -> {reference.parent}: the earth frame converted from {ours} to {theirs} ({angle:.0f} deg)"


def score(
    reference: AttitudeSeries,
    devices: Mapping[str, AttitudeSeries],
    *,
    align: str = "none",
    alignments: Mapping[str, Alignment] | None = None,
    true_alignments: Mapping[str, Alignment] | None = None,
    mask: MaskSpec = None,
    max_interval_s: float = DEFAULT_MAX_INTERVAL_S,
    attribution: Sequence[str] = (),
    health: Sequence[Any] = (),
    windows: tuple[str, ...] = DEFAULT_WINDOWS,
    thresholds: Thresholds = Thresholds(),
) -> ScoreResult:
    """Score each device against the reference.

    Args:
        reference: ``q_ab`` of the reference (e.g. Vicon world <- L-frame), the time base.
        devices: name -> device attitude, ``q_ab`` for the same frames a <- b.
        align: ``"none"``: the devices are already synchronised (same clock) and aligned
            (same frames; a device whose earth frame declares another convention than the
            reference's, e.g. ``nwu`` against ``enu``, is converted to it, never scored as
            an error); otherwise the name of the method that found ``alignments``.
        alignments: device name -> its alignment (every device, unless ``align="none"``). An alignment
            that is not ``observable`` (a single-axis split left open) gives the total, heading and
            inclination errors, and roll, pitch and yaw as NaN: they are not defined there.
        true_alignments: device name -> the true alignment (synthetic recordings): the result
            then also holds the errors scored with it and the alignment's own error.
        mask: which reference samples to score (see :func:`select_mask`).
        max_interval_s: device sample intervals longer than this are not interpolated.
        attribution: data attributions to carry into the result (e.g. BROAD's licence).
        health: the data-health findings to carry into the result (:class:`imubench.health.Finding`).
        windows: the relative errors' windows (:func:`imubench.measures.over_time.window_pairs`).
        thresholds: the levels the settling and the rest / motion split decide by
            (:class:`~imubench.measures.over_time.Thresholds`).

    Returns:
        A :class:`ScoreResult`; every device is scored on the masked reference samples it
        covers, and the ones it does not cover are counted.
    """
    if not devices:
        raise ImubenchError("expected at least one device to score")
    alignments = dict(alignments or {})
    if align == "none" and alignments:
        raise ImubenchError("align='none' scores the devices as they are: pass no alignments")
    missing = [name for name in devices if align != "none" and name not in alignments]
    if missing:
        raise ImubenchError(f"align={align!r} needs an alignment for every device; missing: {missing}")
    sel, mask_name = select_mask(reference, mask)
    if not sel.any():
        raise ImubenchError(f"the mask {mask_name} selects no reference sample", source=reference.source)
    ref = reference.subset(sel)
    moving_all = in_motion(reference.t_s, reference.q_wxyz, threshold_rad_s=thresholds.rest_rad_s)  # the samples file's too
    moving = moving_all[sel]
    whole = None if sel.all() else reference  # a filter's settling counts from its first output, whatever the mask

    def one(name: str) -> DeviceScore:
        recorded = devices[name]
        alignment = alignments.get(name)
        conversion = None
        if alignment is None:
            recorded, conversion = _same_earth(recorded, reference)
        errors, n_outside, n_gaps, samples = _errors(ref, alignment.apply(recorded, reference) if alignment else recorded, name, max_interval_s,
                                                     windows, moving, recorded, alignment, whole, thresholds)
        if alignment is not None and not alignment.diagnostics.get("observable", True):
            errors = per_axis_undefined(errors)
        true, truth_error, true_samples, t_al = None, None, None, None
        if true_alignments and name in true_alignments:
            t_al = true_alignments[name]
            try:
                true, _, _, true_samples = _errors(ref, t_al.apply(recorded, reference), name, max_interval_s, windows, moving, recorded, t_al,
                                                   whole, thresholds)
            except ImubenchError as err:
                raise ImubenchError(f"the truth's clock and frames do not fit this device's data (is the truth of another "
                                    f"recording, or were the device's times changed?): {err.message}", source=recorded.source) from None
            if alignment is not None:
                truth_error = TruthError.between(alignment, t_al, recorded.parent)
        return DeviceScore(
            recorded.source, devices[name].parent, recorded.child, errors, n_outside, n_gaps, alignment, true, truth_error,
            attitude=recorded, samples=samples, true_samples=true_samples, true_alignment=t_al, frame_conversion=conversion,
        )

    # the devices a thread each where the recording is not long (each is its own: the same bits as one after the other)
    scores = dict(zip(devices, in_threads([functools.partial(one, name) for name in devices], enabled=worth_threads(len(ref)))))
    return ScoreResult(
        reference_source=reference.source,
        reference_parent=reference.parent,
        reference_child=reference.child,
        n_reference=len(reference),
        n_reference_gaps=len(reference.gap_t_s),
        align=align,
        mask=mask_name,
        n_masked=int(sel.sum()),
        devices=scores,
        attribution=tuple(attribution),
        reference=reference,
        health=tuple(health),
        selected=sel,
        moving=moving_all,
    )
