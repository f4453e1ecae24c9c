"""What is scored beside an alignment, so that a score says when it may be wrong.

- Beside a fitted alignment (fast, GA+DTW), :func:`absolute_scores` (of :func:`absolute_jobs`' fits): the device scored with an alignment
  that takes nothing from its output (the rig's, else physics), the mean error the fit absorbed, and
  what that check says of the inputs (:data:`GROSS_ERRORS` fail the fitted score too;
  :data:`MAGNETIC` flag it).
- With the method ``none``, :func:`synchronised_check`: the claim that the files are synchronised and aligned, tested:
  each raw device's gyro against the reference as the files are, and every device's scored pairs against the
  rotations that align them best (a quaternion order, a conjugation, a gyro axis swapped, another recording fail
  the device).

Pure numpy; no I/O.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.latency import SensorLatency
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.measures.metrics import broad_errors_rad
from imubench.measures.over_time import DEFAULT_WINDOWS, Thresholds
from imubench.pipeline.score import AbsoluteScore, MaskSpec, score
from imubench.sync.alignment import Acceptance, Alignment
from imubench.sync.methods import METHODS, AlignMethod, AlignOptions, AlignRequest, run_fit

#: Failures of the raw-gyro check that say the inputs are wrong (not that the fit is weak): they fail a fitted
#: alignment of the same device too (:func:`imubench.sync.physics.rate_mismatch`, :func:`imubench.sync.accept`).
GROSS_ERRORS = ("rates_mirrored", "rates_disagree", "gyro_residual", "peak_correlation")
#: What the physics beside a fitted method says of the field: a fit of a magnetic estimator then absorbs a moving heading.
MAGNETIC = ("field_disturbed", "hard_iron_changed", "frames_disagree")


def claimed_alignment(q_ref: Any, q_dev: Any, acceptance: Acceptance = Acceptance()) -> tuple[tuple[str, ...], tuple[str, ...], dict[str, float]]:
    """The claim that scored pairs (``q_ref``, ``q_dev``: the reference's and the device's attitudes in the reference's
    frames at the same times, as the method ``none`` scores them) are aligned, against the rotations ``q_ref ~ A q_dev B``
    that align them best (:func:`imubench.sync.fast.closed_form_rotations`), compared by what each leaves (RMS angle;
    under a single-axis motion the best rotations are a family, what they leave is not): the failures (the claim is
    wrong: it leaves ``max_claim_deg`` more than the best rotations, or the best leave more than that, or a common
    mistake of :data:`imubench.sync.gross.MISTAKES` undone explains a pair the claim leaves more than that of, named),
    the flags (``claim_differs``: it leaves ``claim_flag_deg`` more) and what was measured."""
    from imubench.sync.fast import closed_form_rotations
    from imubench.sync.gross import BETTER_BY, MISTAKES

    def fit(a_ref: Any, a_dev: Any) -> float:
        a, b, _ = closed_form_rotations(a_ref, a_dev)
        return rot.rms_angle_between(a_ref, rot.multiply(rot.multiply(a, a_dev), b), degrees=True)

    q_ref, q_dev = np.asarray(q_ref, dtype=float), np.asarray(q_dev, dtype=float)
    claimed, best = rot.rms_angle_between(q_ref, q_dev, degrees=True), fit(q_ref, q_dev)
    measured = {"claim_residual_deg": claimed, "best_residual_deg": best}
    limit = acceptance.max_claim_deg
    explained = []
    if claimed > limit:
        for mistake, undo in MISTAKES.items():
            for which in ("reference", "device"):
                r2 = fit(undo(q_ref), q_dev) if which == "reference" else fit(q_ref, undo(q_dev))
                if r2 < BETTER_BY * best:
                    explained.append((r2, f"the {which}'s quaternions read as {mistake}"))
    failures, flags = [], []
    if claimed - best > limit or best > limit or explained:
        named = ": quaternions in another order or convention, another recording, or another clock"
        if explained:  # two mistakes can explain one pair (a reorder and a conjugation of the other file compose to a rotation)
            explained.sort()
            named = (f"; with {explained[0][1]}, they are aligned ({explained[0][0]:.2f} deg RMS left"
                     + "".join(f"; or with {what}, {r:.2f}" for r, what in explained[1:]) + ": the fit cannot tell which file)")
        failures.append(f"claim_wrong: the files are not synchronised and aligned as the method none takes them: as given they differ by "
                        f"{claimed:.1f} deg RMS, the rotations that align them best leave {best:.1f} (at most {limit:g} expected of either, "
                        f"and between them){named}; score with the method fast or physics to find the alignment")
    elif claimed - best > acceptance.claim_flag_deg:
        flags.append(f"claim_differs: as given the files differ by {claimed:.1f} deg RMS, the rotations that align them best leave {best:.1f}: "
                     "they are not aligned as stated, or the device's mean error is that large")
    return tuple(failures), tuple(flags), measured


def synchronised_check(devices: dict, reference: AttitudeSeries, raw: Mapping[str, ImuSeries], acceptance: Acceptance = Acceptance()) -> dict:
    """With the method ``none`` (nothing fitted), the claim tested: each raw device's gyro against the reference as they are
    (a quaternion order, a conjugation, a gyro axis swapped; :func:`~imubench.sync.physics.rate_mismatch`), and every
    device's scored pairs against the rotations that align them best (:func:`claimed_alignment`). A wrong claim fails
    the device (its score is then ``unreliable``), with the identity alignment ``none`` assumes."""
    from imubench.sync.physics import synchronised_rates_check

    out = dict(devices)
    for name, dev in devices.items():
        failure: tuple[str, ...] = synchronised_rates_check(reference, raw[name]) if name in raw else ()
        flags: tuple[str, ...] = ()
        diagnostics: dict[str, Any] = {"observable": True, "assumed": "synchronised and aligned (method none)"}
        if dev.samples is not None and len(dev.samples.t_s) >= 10:
            wrong, flags, measured = claimed_alignment(dev.samples.q_ref_wxyz, dev.samples.q_dev_wxyz, acceptance)
            failure += wrong
            diagnostics.update(measured)
        if failure or flags:
            out[name] = dataclasses.replace(dev, alignment=Alignment(
                [1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, "none", status="failed" if failure else "ok", failure=failure,
                flags=flags, diagnostics=diagnostics))
    return out


#: An absolute alignment of one device: its method and the alignment, or why there is none (the fit's error).
AbsoluteFit = tuple[str, Alignment | ImubenchError]


def absolute_jobs(fit_reference: AttitudeSeries, estimated: Mapping[str, AttitudeSeries], attitudes: Mapping[str, AttitudeSeries],
                  raw: Mapping[str, ImuSeries], truths: Mapping[str, Alignment] | None, options: AlignOptions,
                  latency_s: Mapping[str, SensorLatency] | None = None) -> dict[str, tuple[AlignMethod, Callable[[], AbsoluteFit]]]:
    """For each device of ``attitudes`` that has one, the method of its absolute alignment (the rig's with ``options.rig``, else
    physics for a raw device) and the job that fits it on ``fit_reference``, giving what :func:`absolute_scores` takes: the
    jobs are their own, so they may run beside the fitted alignments (:func:`imubench.core.threads.in_threads`)."""
    jobs = {}
    for name in attitudes:
        method = "rig" if options.rig is not None and name in options.rig.devices else "physics" if name in raw else None
        if method is None:
            continue
        request = AlignRequest(name, fit_reference, estimated[name] if name in raw else attitudes[name], raw.get(name), (truths or {}).get(name), None,
                               dataclasses.replace(options, settings=None, body_from="attitude", held=None),
                               (latency_s or {}).get(name))

        def job(method: str = method, request: AlignRequest = request) -> AbsoluteFit:
            try:
                return method, run_fit(METHODS[method], request).alignment
            except ImubenchError as err:
                return method, err

        jobs[name] = (METHODS[method], job)
    return jobs


def absolute_scores(devices: dict, reference: AttitudeSeries, fits: Mapping[str, AbsoluteFit], attitudes: Mapping[str, AttitudeSeries],
                    mask: MaskSpec, max_interval_s: float, *, windows: tuple[str, ...] = DEFAULT_WINDOWS,
                    thresholds: Thresholds = Thresholds()) -> dict:
    """Beside each fitted alignment, the device scored with one that takes nothing from its output (``fits``, from the jobs of
    :func:`absolute_jobs`: the rig's, else physics for a raw device); the fitted score is alignment-invariant,
    the absolute one is the error, and the mean rotation between the two aligned attitudes is the mean
    error the fit absorbed. Where there is none (an attitude-only device without a rig, or physics failing), why."""
    out = {}
    for name, dev in devices.items():
        if name not in fits:
            out[name] = dataclasses.replace(dev, absolute=AbsoluteScore(None, unavailable="an attitude-only device: give a rig "
                                                                        "calibration (imubench calibrate) for its absolute score"))
            continue
        method, al = fits[name]
        try:
            if isinstance(al, ImubenchError):
                raise al
            gross = tuple(reason for reason in al.failure if reason.split(":")[0] in GROSS_ERRORS)
            if gross and dev.alignment is not None:  # the inputs are wrong, whatever the fit made of them
                dev = dataclasses.replace(dev, alignment=dataclasses.replace(
                    dev.alignment, status="failed", failure=dev.alignment.failure + tuple(f"{method} check: {g}" for g in gross)))
            magnetic = sorted({r.split(":")[0] for r in (*al.failure, *al.flags)} & set(MAGNETIC))
            if magnetic and dev.alignment is not None:  # a fit to a magnetic estimator's output takes in its disturbed heading
                dev = dataclasses.replace(dev, alignment=dataclasses.replace(dev.alignment, flags=dev.alignment.flags + (
                    f"magnetic_disturbance: {method} finds {', '.join(magnetic)}: the estimator's heading moves with the field, and "
                    "the fitted q_world and clock drift take part of that in (their uncertainties do not hold it)",)))
            if al.status != "ok":
                raise ImubenchError(f"the {method} alignment failed: {'; '.join(al.failure)}")
            scored = score(reference, {name: attitudes[name]}, align=method, alignments={name: al}, mask=mask,
                           max_interval_s=max_interval_s, windows=windows, thresholds=thresholds).devices[name]
        except ImubenchError as err:
            out[name] = dataclasses.replace(dev, absolute=AbsoluteScore(method, unavailable=err.message))
            continue
        # the mean rotation from the absolute to the fitted aligned attitude: the fit's absorbed mean error (the
        # angle between the two q_world when the q_body agree, and defined when a single-axis split is open)
        _, i, j = np.intersect1d(dev.samples.t_s, scored.samples.t_s, return_indices=True)
        between = rot.multiply(dev.samples.q_dev_wxyz[i], rot.conjugate(scored.samples.q_dev_wxyz[j]))
        absorbed = float(np.degrees(rot.angle(rot.mean_rotation(between))))
        broad = broad_errors_rad(scored.samples.q_ref_wxyz, scored.samples.q_dev_wxyz)
        out[name] = dataclasses.replace(dev, absolute=AbsoluteScore(
            method, scored.errors, absorbed_mean_error_deg=absorbed,
            absorbed_total_deg=scored.errors.total_rmse_deg - dev.errors.total_rmse_deg, alignment=al,
            per_sample_deg=(scored.samples.t_s, *(np.degrees(v) for v in (broad.total, broad.heading, broad.inclination)))))
    return out
