"""The evaluation path, once: a recording -> health -> estimate -> align -> score (pure numpy; no I/O, no printing).

::

    Session: the reference attitude + each device (raw IMU or attitude) + the truth of a simulation
      -> health:   data-health checks of every stream                    (imubench.health)
      -> estimate: raw-IMU devices through the named estimator           (imubench.estimators)
      -> align:    one method of METHODS per device: clock, q_world, q_body  (imubench.sync.methods; beside a
                   fitted method, the absolute alignments too; the devices a thread each where the methods may)
      -> score:    SLERP onto the reference, metrics over a mask          (imubench.pipeline.score)
      -> an absolute alignment's stated uncertainty through the score: fails what the recording leaves too uncertain
                                                                         (imubench.pipeline.score_sigma)
      -> beside a fitted alignment, the absolute score                   (imubench.pipeline.absolute)
      -> with ``fit_on``, in-sample and held-out errors                   (imubench.pipeline.crossval)
      -> ScoreResult, with its provenance

:func:`evaluate` is what ``imubench score``, ``imubench paper`` and ``imubench batch`` call, and
what a Python user calls: build a :class:`~imubench.pipeline.session.Session` (:mod:`imubench.pipeline.loading` reads
one from files or a recording folder; :meth:`Session.from_simulation` makes one from the virtual
lab), pick a method, read the typed result. :func:`calibrate` measures a rig on a session.

The alignment methods (``none``, ``truth``, ``fast``, ``ga-dtw``, ``physics``, ``rig``, and any an entry
point adds) are the registry :data:`~imubench.sync.methods.METHODS`; a new method is written beside its
algorithm in :mod:`imubench.sync` (docs/architecture.md).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from typing import Any

from imubench import health
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.core.stages import Stages
from imubench.core.threads import in_threads, worth_threads
from imubench.measures.over_time import DEFAULT_WINDOWS, Thresholds
from imubench.pipeline.absolute import absolute_jobs, absolute_scores, synchronised_check
from imubench.pipeline.crossval import cross_validate
from imubench.pipeline.score import DEFAULT_MAX_INTERVAL_S, MaskSpec, ScoreResult, score, select_mask
from imubench.pipeline.score_sigma import gate
from imubench.pipeline.session import Session
from imubench.sync import alignment_from_truth
from imubench.sync import methods as align_methods
from imubench.sync.alignment import Acceptance, Alignment
from imubench.sync.methods import METHODS, AlignMethod, AlignOptions, AlignRequest, Fit, run_fit
from imubench.sync.rig import Rig

__all__ = ["METHODS", "Acceptance", "AlignOptions", "Session", "calibrate", "estimate_devices", "evaluate"]


def estimate_devices(
    session: Session, estimator: str | None, params: Mapping[str, Any] | None = None
) -> tuple[dict[str, AttitudeSeries], dict[str, ImuSeries]]:
    """Each device's attitude (raw-IMU devices through ``estimator`` with ``params``), and the raw
    data of those that had them."""
    if params and estimator is None:
        raise ImubenchError("estimator parameters (params) need an estimator to run them", option="estimator")
    attitudes: dict[str, AttitudeSeries] = {}
    raw: dict[str, ImuSeries] = {}
    for name, recorded in session.devices.items():
        if isinstance(recorded, ImuSeries):
            if estimator is None:
                raise ImubenchError(f"device {name!r} is raw IMU data: name an estimator to score it", source=recorded.source, option="estimator")
            from imubench import estimators

            attitudes[name], raw[name] = estimators.estimate(recorded, estimator, **dict(params or {})), recorded
        elif isinstance(recorded, AttitudeSeries):
            attitudes[name] = recorded
        else:
            raise ImubenchError(f"device {name!r}: expected an AttitudeSeries or an ImuSeries, got {type(recorded).__name__}")
    return attitudes, raw


def _true_alignments(session: Session, attitudes: Mapping[str, AttitudeSeries], required: bool) -> dict[str, Alignment] | None:
    """The true alignment of every device the truth can place (``required``: of every device)."""
    if session.truth is None:
        return None
    out = {}
    for name, attitude in attitudes.items():
        try:
            out[name] = alignment_from_truth(session.truth, name, attitude.parent)
        except ImubenchError:
            if required:
                raise
    return out


def evaluate(
    session: Session,
    *,
    method: str = "none",
    estimator: str | None = None,
    params: Mapping[str, Any] | None = None,
    options: AlignOptions = AlignOptions(),
    mask: MaskSpec = None,
    max_interval_s: float = DEFAULT_MAX_INTERVAL_S,
    mask_unhealthy: bool = False,
    windows: tuple[str, ...] = DEFAULT_WINDOWS,
    thresholds: Thresholds = Thresholds(),
) -> ScoreResult:
    """Estimate, check, align and score every device of ``session``.

    Args:
        session: the recording (:class:`~imubench.pipeline.session.Session`).
        method: the alignment method, a name of :data:`~imubench.sync.methods.METHODS`.
        estimator: the estimator that turns raw-IMU devices into attitudes
            (:func:`imubench.estimators.available`); needed when a device is raw.
        params: the estimator's parameters.
        options: what the alignment holds, fits on and takes q_body from (:class:`AlignOptions`).
        mask: the reference samples to score (:func:`imubench.pipeline.score.select_mask`).
        max_interval_s: device sample intervals longer than this are not interpolated, seconds.
        mask_unhealthy: leave the maskable spans the data-health checks find (:mod:`imubench.health`:
            saturation, repeated samples, reference glitches) out of the fit and the score; else they
            are only flagged.
        windows: the relative errors' windows (:func:`imubench.measures.over_time.window_pairs`: ``"100f"``
            samples, ``"1s"`` seconds).
        thresholds: the levels the settling (convergence, excursions) and the rest / motion split decide by
            (:class:`~imubench.measures.over_time.Thresholds`).

    Returns:
        The :class:`~imubench.pipeline.score.ScoreResult`; with a truth, each device also holds its errors
        with the true alignment and the alignment's own error; with ``options.fit_on``, its
        in-sample and held-out errors (``cross_validation``); each device's ``details`` is the
        method's own result.
    """
    spec = align_methods.get(method)
    align_methods.check_options(spec, options, session.devices, session.reference, session.truth is not None)
    stages = Stages()
    with stages("estimate"):
        estimated, raw = estimate_devices(session, estimator, params)
    truths = _true_alignments(session, estimated, required=spec.needs_truth)
    # with mask_unhealthy, the attitudes lose their unhealthy spans; methods that fit the raw sensors keep the
    # estimator's whole output beside them (they need the two on the same stamps; their acceptance test
    # watches the gyro fit)
    with stages("health"):
        reference, attitudes, findings = health.check_streams(session.reference, estimated, raw, session.findings,
                                                              mask_unhealthy=mask_unhealthy)
    if options.held is not None:
        missing = [name for name in attitudes if name not in options.held]
        if missing:
            raise ImubenchError(f"the held alignments have none for device(s) {missing}")
    fit_reference = reference if options.fit_on is None else reference.subset(select_mask(reference, options.fit_on)[0])
    with stages("align"):
        # each device's fit, and beside a fitted method each device's absolute alignment (it takes nothing from the fit), a
        # thread per core where every method may
        requests = {
            name: AlignRequest(name, fit_reference, estimated[name] if name in raw and (spec.needs_raw or spec.needs_rig) else attitude,
                               raw.get(name), (truths or {}).get(name), (options.held or {}).get(name), options, session.latency_s.get(name))
            for name, attitude in (attitudes.items() if spec.fit is not None else ())
        }
        absolute = absolute_jobs(fit_reference, estimated, attitudes, raw, truths, options, session.latency_s) if spec.fitted else {}
        jobs = [functools.partial(run_fit, spec, r) for r in requests.values()] + [job for _, job in absolute.values()]
        done = in_threads(jobs, enabled=spec.threads and all(m.threads for m, _ in absolute.values()) and worth_threads(len(reference)))
        fits: dict[str, Fit] = dict(zip(requests, done[:len(requests)]))
        absolute_fits = dict(zip(absolute, done[len(requests):]))
    alignments = {name: f.alignment for name, f in fits.items()}
    with stages("health"):
        reference, findings = health.alignment_findings(reference, alignments, findings, mask_unhealthy)
    with stages("score"):
        result = score(
            reference, attitudes, align=method, alignments=alignments, true_alignments=truths,
            mask=mask, max_interval_s=max_interval_s, attribution=session.attribution, health=findings, windows=windows, thresholds=thresholds,
        )
    devices = {name: dataclasses.replace(d, details=fits[name].details if name in fits else None, estimator=estimator if name in raw else None)
               for name, d in result.devices.items()}
    if spec.fit is not None and not spec.fitted:  # an absolute alignment: its stated uncertainty through the score, and the gate
        with stages("score uncertainty"):
            devices = {name: gate(d, options.acceptance.max_score_sigma_deg) for name, d in devices.items()}
    if spec.fit is None:
        with stages("gyro check"):
            devices = synchronised_check(devices, session.reference, raw, options.acceptance)
    if spec.fitted:
        with stages("absolute"):
            devices = absolute_scores(devices, reference, absolute_fits, attitudes, mask, max_interval_s, windows=windows,
                                      thresholds=thresholds)
    if options.fit_on is not None:
        with stages("cross-validation"):
            devices = cross_validate(devices, reference, attitudes, method, alignments, options.fit_on, mask, max_interval_s)
    provenance = _provenance(session, spec, estimator, params, options, mask_unhealthy, raw)
    provenance["timing_s"] = {**session.timing_s, **stages.seconds}
    return dataclasses.replace(result, devices=devices, provenance=provenance)


def _settings_dict(settings: Any) -> Any:
    if settings is None:
        return None
    if dataclasses.is_dataclass(settings):
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(settings).items()}
    return repr(settings)


def _provenance(session: Session, spec: AlignMethod, estimator: str | None, params: Mapping[str, Any] | None,
                options: AlignOptions, mask_unhealthy: bool, raw: Mapping[str, ImuSeries]) -> dict[str, Any]:
    """What made a result: the imubench version, the estimator and its parameters (for the raw devices),
    the method and its settings (None: the defaults), the input files with their sizes and digests."""
    from imubench import __version__

    return {
        "imubench": __version__,
        "estimator": {"name": estimator, "params": dict(params or {}), "devices": sorted(raw)} if estimator else None,
        "method": {"name": spec.name, "settings": _settings_dict(options.settings), "held": sorted(options.held or {}),
                   "hold": options.hold if options.held else None, "fit_on_s": [list(iv) for iv in options.fit_on] if options.fit_on else None,
                   "body_from": options.body_from, "rig": options.rig.recording if options.rig is not None else None,
                   "acceptance": _settings_dict(options.acceptance)},
        "mask_unhealthy": mask_unhealthy,
        "reference_delay_s": session.reference_delay_s,
        "inputs": [dict(i) for i in session.inputs],
    }


def calibrate(session: Session, *, settings: Any = None, tolerance_deg: float | None = None) -> Rig:
    """A rig calibration from ``session``, a rotation-rich recording of the rig (trial B):
    :func:`imubench.sync.calibrate.calibrate` on its reference, devices and declared latencies. ``settings`` are the
    physics method's (:class:`~imubench.sync.physics.PhysicsSettings`); what the recording does not identify to
    ``tolerance_deg`` (1-sigma; default :data:`~imubench.sync.calibrate.RIG_TOLERANCE_DEG`) is the rig's ``weak``."""
    from imubench.sync import calibrate as calibration

    return calibration.calibrate(session.reference, session.devices, latency_s=session.latency_s, settings=settings,
                                 tolerance_deg=calibration.RIG_TOLERANCE_DEG if tolerance_deg is None else tolerance_deg)
