"""The evaluation path, once: a recording -> estimate -> align -> score (pure numpy; no I/O, no printing).

::

    Session: the reference attitude + each device (raw IMU or attitude) + the truth of a simulation
      -> estimate: raw-IMU devices through the named estimator           (imubench.estimators)
      -> align:    one method of METHODS per device: clock, q_world, q_body  (imubench.sync)
      -> score:    SLERP onto the reference, metrics over a mask          (imubench.score)
      -> ScoreResult (+ in-sample / held-out errors with ``fit_on``)

:func:`evaluate` is what ``imubench score``, ``imubench paper`` and ``imubench batch`` call, and
what a Python user calls: build a :class:`Session` (:mod:`imubench.loading` reads one from files
or a recording folder; :meth:`Session.from_simulation` makes one from the virtual lab), pick a
method, read the typed result.

Alignment methods are entries of :data:`METHODS` (``none``, ``truth``, ``fast``, ``ga-dtw``). A new
method is one :class:`AlignMethod` passed to :func:`register`: a function from an
:class:`AlignRequest` (one device) to a :class:`Fit`, and the options it accepts.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from imubench import markers
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.health import Finding
from imubench.score import DEFAULT_MAX_INTERVAL_S, MaskSpec, ScoreResult, score, select_mask
from imubench.sync import Acceptance, Alignment, accept, alignment_from_truth
from imubench.sync.rig import Rig, RigDevice


@dataclass(frozen=True)
class Session:
    """One recording, ready to evaluate.

    Attributes:
        reference: the reference attitude ``q_refworld_refbody`` (e.g. Vicon world <- L-frame),
            the time base of the score.
        devices: device name -> its recording: an :class:`AttitudeSeries` (``q_devearth_dev``,
            device clock) or a raw :class:`ImuSeries` (device clock and frame) that an
            estimator turns into one.
        truth: the ``truth.json`` document of a simulated recording, else None.
        attribution: data attributions that must travel with results made from it.
        skipped: devices of the recording that were left out (raw IMU with no estimator named).
        latency_s: device name -> its declared sensor latency (:func:`imubench.core.latency.parse_latency`),
            for the raw devices that declare one.
        findings: what the readers found wrong with the files themselves (a file cut short, angles
            that look like radians: :class:`~imubench.health.Finding`); :func:`evaluate` adds the
            checks of the data.
        inputs: the files the session was read from: ``path``, ``bytes`` and ``sha256`` each
            (:func:`imubench.loading.load_session` fills it), for the result's provenance.
        reference_delay_s: seconds that were added to the reference's stamps as read (``--reference-delay``).
    """

    reference: AttitudeSeries
    devices: Mapping[str, AttitudeSeries | ImuSeries]
    truth: Mapping[str, Any] | None = None
    attribution: tuple[str, ...] = ()
    skipped: tuple[str, ...] = ()
    latency_s: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    findings: tuple[Finding, ...] = ()
    inputs: tuple[Mapping[str, Any], ...] = ()
    reference_delay_s: float = 0.0

    @classmethod
    def from_simulation(cls, sim: Any, devices: Sequence[str] = ("wb3", "ic3"), *, marker_method: str = "fit") -> Session:
        """A :class:`~imubench.sim.Simulation` as a session: the Vicon markers' L-frame attitude as
        reference, the named devices (``wb3``: raw IMU; ``ic3``: the InertiaCube3's attitude), the truth."""
        return cls(
            markers.to_attitude(sim.vicon, method=marker_method),
            {name: getattr(sim, name) for name in devices},
            sim.truth_document(),
            latency_s={name: v for name, v in sim.declared_latency().items() if name in devices},
        )


@dataclass(frozen=True)
class AlignOptions:
    """How the devices are aligned (what a method does not accept is an error, never ignored).

    Attributes:
        held: device name -> a saved alignment whose rotations are held (from another recording
            of the same rig, e.g. a free-rotation trial); only the rest is estimated.
        hold: what ``held`` fixes: ``"both"`` (q_world and q_body), ``"body"`` or ``"world"``.
        fit_on: reference intervals ``(start_s, end_s)`` to fit the alignment on; the result then
            also holds the errors inside them (in-sample) and outside them (held out).
        body_from: ``"attitude"``, or ``"gyro"``: q_body from a raw device's gyro alone.
        settings: the method's settings (:class:`~imubench.sync.fast.FastSettings`,
            :class:`~imubench.sync.ga_dtw.GaDtwSettings`, :class:`~imubench.sync.physics.PhysicsSettings`);
            None for its defaults.
        rig: a rig calibration (:class:`~imubench.sync.rig.Rig`, ``imubench calibrate``) for method ``rig``.
        acceptance: what a fit must show to be accepted (:class:`~imubench.sync.Acceptance`); a fit
            that fails it has ``status: "failed"`` and its score is reported as unreliable.
        progress: ``progress(device, done, total)`` for a long fit (GA+DTW: per generation), e.g. a
            progress bar; None for none.
    """

    held: Mapping[str, Alignment] | None = None
    hold: str = "both"
    fit_on: Sequence[tuple[float, float]] | None = None
    body_from: str = "attitude"
    settings: Any = None
    rig: Rig | None = None
    acceptance: Acceptance = Acceptance()
    progress: Callable[[str, int, int], None] | None = dataclasses.field(default=None, compare=False)


@dataclass(frozen=True)
class AlignRequest:
    """What an alignment method gets for one device.

    Attributes:
        name: the device.
        reference: the reference attitude to fit on (``q_refworld_refbody``; the ``fit_on`` part only).
        device: the device attitude ``q_devearth_dev`` on the device clock.
        raw: the raw IMU data the attitude came from (device clock and frame), or None.
        truth: the true alignment of a simulated recording, or None.
        held: the saved alignment to hold (:attr:`AlignOptions.held`), or None.
        options: the options of the call.
        latency_s: the device's declared sensor latency, or None.
    """

    name: str
    reference: AttitudeSeries
    device: AttitudeSeries
    raw: ImuSeries | None
    truth: Alignment | None
    held: Alignment | None
    options: AlignOptions
    latency_s: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class Fit:
    """What an alignment method returns: the alignment, and its own full result (``details``: e.g.
    GA+DTW's warp path for figures) or None."""

    alignment: Alignment
    details: Any = None


@dataclass(frozen=True)
class AlignMethod:
    """An alignment method: its name, a one-line summary (the CLI's help), the function that aligns
    one device (None for ``none``: the devices are scored as they are), and what it accepts.

    Attributes:
        holds: can hold saved rotations (:attr:`AlignOptions.held`).
        fits_part: can fit on part of the reference (:attr:`AlignOptions.fit_on`).
        uses_gyro: can take q_body from the raw gyro (:attr:`AlignOptions.body_from`).
        needs_truth: needs a simulated recording's truth.
        needs_raw: needs every device's raw IMU data.
        needs_rig: needs a rig calibration (:attr:`AlignOptions.rig`).
        fitted: fits the rotations to the estimator's output (so absorbs its mean error): the result
            then also holds each device's absolute score (physics, or the rig's) beside.
        centred: the method gets every time less a whole second near the start of its clock
            (:func:`run_fit`; its alignment is moved back), so epoch timestamps fit as well as
            zero-based ones; off, it gets the times as recorded.
    """

    name: str
    summary: str
    fit: Callable[[AlignRequest], Fit] | None
    holds: bool = False
    fits_part: bool = False
    uses_gyro: bool = False
    needs_truth: bool = False
    needs_raw: bool = False
    needs_rig: bool = False
    fitted: bool = False
    centred: bool = False


#: The alignment methods by name (:func:`register` adds one).
METHODS: dict[str, AlignMethod] = {}


def register(method: AlignMethod) -> AlignMethod:
    """Add an alignment method to :data:`METHODS` (a name is registered once)."""
    if method.name in METHODS:
        raise ImubenchError(f"an alignment method {method.name!r} is registered already")
    METHODS[method.name] = method
    return method


def _settings(request: AlignRequest, kind: type) -> Any:
    settings = request.options.settings
    if settings is None:
        return kind()
    if not isinstance(settings, kind):
        raise ImubenchError(f"expected {kind.__name__} as the settings of this method, got {type(settings).__name__}")
    return settings


def _fit_truth(request: AlignRequest) -> Fit:
    if request.truth is None:
        raise ImubenchError(f"the truth has no alignment for device {request.name!r}")
    return Fit(request.truth)


def _fit_fast(request: AlignRequest) -> Fit:
    from imubench.sync.fast import FastSettings, align_fast
    from imubench.sync.gross import permutation_check

    held, options = request.held, request.options
    settings = _settings(request, FastSettings)
    al = align_fast(
        request.reference,
        request.device,
        settings,
        q_body=held.q_body if held is not None and options.hold in ("both", "body") else None,
        q_world=held.q_world if held is not None and options.hold in ("both", "world") else None,
        gyro=request.raw if options.body_from == "gyro" else None,
    )
    if request.raw is None and held is None:  # attitudes alone: no gyro to check them, so the common mistakes are refitted
        mistaken = permutation_check(request.reference, request.device, al, settings)
        if mistaken:
            al = dataclasses.replace(al, status="failed", failure=al.failure + mistaken)
    return Fit(al)


def _fit_physics(request: AlignRequest) -> Fit:
    from imubench.sync.physics import PhysicsSettings, align_physics

    return Fit(align_physics(request.reference, request.device, request.raw, _settings(request, PhysicsSettings),
                             latency_s=request.latency_s))


def _fit_rig(request: AlignRequest) -> Fit:
    """Every rotation from the rig; the clock from the raw gyro (physics), or for an attitude-only
    device from its attitudes with both rotations held (the fast method's clock)."""
    rig = request.options.rig
    device = rig.devices[request.name]
    if request.raw is not None and device.kind == "raw-imu":
        from imubench.sync.physics import PhysicsSettings, align_rig

        return Fit(align_rig(request.reference, request.device, request.raw, rig, request.name, _settings(request, PhysicsSettings),
                             latency_s=request.latency_s))
    q_world = rig.q_world(request.device.parent)
    if q_world is None:
        raise ImubenchError(f"device {request.name!r}: its earth frame {request.device.parent!r} has no magnetic north to build "
                            "from the rig's field; score it with --method fast")
    held = Alignment(q_world, device.q_body, 0.0, 0.0, "rig")
    fit = _fit_fast(dataclasses.replace(request, held=held, options=dataclasses.replace(request.options, hold="both", settings=None)))
    al = fit.alignment
    uncertainty = {**al.uncertainty, "world_deg": rig.north_deg, "body_deg": device.body_deg}
    diagnostics = {**al.diagnostics, "rig": rig.recording, "body_from": f"rig ({device.method})", "clock_from": "attitude (fast, rotations held)"}
    return Fit(dataclasses.replace(al, method="rig", uncertainty=uncertainty, diagnostics=diagnostics))


def _fit_ga_dtw(request: AlignRequest) -> Fit:
    from imubench.sync.ga_dtw import GaDtwSettings, align_ga_dtw

    report = request.options.progress
    result = align_ga_dtw(request.reference, request.device, _settings(request, GaDtwSettings),
                          progress=None if report is None else (lambda done, total: report(request.name, done, total)))
    return Fit(result.alignment, result)


register(AlignMethod("none", "the files are already synchronised and aligned", None))
register(AlignMethod("truth", "a simulated recording's true clock and frames", _fit_truth, needs_truth=True))
register(AlignMethod("fast", "estimate clock and frames (docs/sync.md)", _fit_fast, holds=True, fits_part=True, uses_gyro=True,
                     fitted=True, centred=True))
register(AlignMethod("ga-dtw", "the paper's GA+DTW (500 x 200; a progress bar shows its ETA)", _fit_ga_dtw, fits_part=True, fitted=True, centred=True))
register(AlignMethod("physics", "clock and frames from the raw sensors, nothing from the estimator's output (docs/sync.md)",
                     _fit_physics, fits_part=True, needs_raw=True, centred=True))
register(AlignMethod("rig", "rotations from a rig calibration (--rig RIG.json), only the clock from this recording",
                     _fit_rig, needs_rig=True, centred=True))


def _time_base(series: AttitudeSeries | ImuSeries) -> float:
    """A whole second near the start of ``series``: its times are fitted relative to it."""
    return float(np.floor(series.t_s[0]))


def _shift(series: Any, dt: float) -> Any:
    if series is None or dt == 0.0:
        return series
    if isinstance(series, AttitudeSeries):
        return dataclasses.replace(series, t_s=series.t_s - dt, gap_t_s=series.gap_t_s - dt)
    return dataclasses.replace(series, t_s=series.t_s - dt)


def _shift_clock(al: Alignment | None, ref_base: float, dev_base: float, *, back: bool = False) -> Alignment | None:
    """``al`` with its clock on device and reference times less their bases (or, ``back``, restored):
    ``t_ref = o + k t_dev`` is ``t_ref - R = (o + k D - R) + k (t_dev - D)``."""
    if al is None or (ref_base == 0.0 and dev_base == 0.0):
        return al
    k = 1.0 + al.drift_ppm * 1e-6
    offset = al.offset_s - k * dev_base + ref_base if back else al.offset_s + k * dev_base - ref_base
    # the offset's uncertainty stays the one at the device's time base, where the recording is (extrapolated
    # to an epoch's device time 0 it would grow by the base times the drift's uncertainty)
    diagnostics = {**al.diagnostics, "time_bases_s": {"reference": ref_base, "device": dev_base}} if back else al.diagnostics
    if back and diagnostics.get("clock_window_offsets"):  # (device time, t_ref - t_dev) at each clock window's centre
        diagnostics["clock_window_offsets"] = [[t + dev_base, o + ref_base - dev_base] for t, o in diagnostics["clock_window_offsets"]]
    curves = dict(al.curves)
    if back and "rate_correlation" in curves:  # offsets t_ref - t_dev at drift 0
        curves["rate_correlation"] = {**curves["rate_correlation"], "offsets_s": curves["rate_correlation"]["offsets_s"] + ref_base - dev_base}
    return dataclasses.replace(al, offset_s=float(offset), diagnostics=diagnostics, curves=curves)


def run_fit(method: AlignMethod, request: AlignRequest) -> Fit:
    """``method`` on ``request`` with every time relative to a whole second near the start of its clock,
    so that epoch timestamps (1.7e9 s) give the fit the same well-scaled problem as zero-based ones; the
    alignment returned is on the original times (for a method that is :attr:`AlignMethod.centred`), and
    has passed or failed its acceptance test (:func:`imubench.sync.accept`, ``options.acceptance``)."""
    r0, d0 = (_time_base(request.reference), _time_base(request.device)) if method.centred else (0.0, 0.0)
    centred = dataclasses.replace(
        request, reference=_shift(request.reference, r0), device=_shift(request.device, d0), raw=_shift(request.raw, d0),
        truth=_shift_clock(request.truth, r0, d0), held=_shift_clock(request.held, r0, d0),
    )
    fit = method.fit(centred)
    al = _shift_clock(fit.alignment, r0, d0, back=True)
    held = request.held is not None and request.options.hold == "both"
    interval = float(np.median(np.diff(request.device.t_s))) if len(request.device) > 1 else 0.0
    return dataclasses.replace(fit, alignment=accept(al, interval, rotations_fitted=method.fitted and not held,
                                                     settings=request.options.acceptance))


def _method(name: str) -> AlignMethod:
    if name not in METHODS:
        raise ImubenchError(f"unknown alignment method {name!r}: expected one of {list(METHODS)}")
    return METHODS[name]


def _check_options(method: AlignMethod, options: AlignOptions, session: Session) -> None:
    if options.hold not in ("both", "body", "world"):
        raise ImubenchError(f"hold: expected 'both', 'body' or 'world', got {options.hold!r}")
    if options.body_from not in ("attitude", "gyro"):
        raise ImubenchError(f"body_from: expected 'attitude' or 'gyro', got {options.body_from!r}")
    if options.held is not None and not method.holds:
        raise ImubenchError(f"--alignment (held rotations) needs a method that estimates this recording's clock: "
                            f"{', '.join(m.name for m in METHODS.values() if m.holds)}; not {method.name!r}")
    if options.fit_on is not None:
        if not method.fits_part:
            raise ImubenchError(f"--fit-on needs a method that fits an alignment: "
                                f"{', '.join(m.name for m in METHODS.values() if m.fits_part)}; not {method.name!r}")
        if isinstance(options.fit_on, str):
            raise ImubenchError(f"--fit-on takes START:END seconds, got {options.fit_on!r}")
    if options.body_from == "gyro":
        if not method.uses_gyro:
            raise ImubenchError(f"--body-from gyro needs a method that uses it: "
                                f"{', '.join(m.name for m in METHODS.values() if m.uses_gyro)}; not {method.name!r}")
        if not any(isinstance(d, ImuSeries) for d in session.devices.values()):
            raise ImubenchError("--body-from gyro needs raw-IMU devices (a recording folder's, or --device raw files) and --filter")
    if method.needs_raw:
        cooked = [name for name, d in session.devices.items() if not isinstance(d, ImuSeries)]
        if cooked:
            raise ImubenchError(f"--method {method.name} needs raw IMU data, and device(s) {cooked} give an attitude only: "
                                "score them with --method fast (or leave them out: --only NAME)")
    if method.needs_rig:
        if options.rig is None:
            raise ImubenchError(f"--method {method.name} needs a rig calibration: --rig RIG.json (imubench calibrate)")
        options.rig.check((session.reference.parent, session.reference.child), {
            name: ("raw-imu" if isinstance(d, ImuSeries) else "attitude", d.frame if isinstance(d, ImuSeries) else d.child)
            for name, d in session.devices.items()})
    elif options.rig is not None and not method.fitted:
        raise ImubenchError(f"a rig calibration (--rig) goes with --method rig, or beside a fitted method (fast, ga-dtw), "
                            f"not {method.name!r}")
    if method.needs_truth and session.truth is None:
        raise ImubenchError(f"--method {method.name} needs a simulated recording folder (with truth.json)")


def estimate_devices(
    session: Session, estimator: str | None, params: Mapping[str, Any] | None = None
) -> tuple[dict[str, AttitudeSeries], dict[str, ImuSeries]]:
    """Each device's attitude (raw-IMU devices through ``estimator`` with ``params``), and the raw
    data of those that had them."""
    if params and estimator is None:
        raise ImubenchError("--param needs --filter (estimator parameters need an estimator)")
    attitudes: dict[str, AttitudeSeries] = {}
    raw: dict[str, ImuSeries] = {}
    for name, recorded in session.devices.items():
        if isinstance(recorded, ImuSeries):
            if estimator is None:
                raise ImubenchError(f"device {name!r} is raw IMU data: name an estimator (--filter NAME) to score it", source=recorded.source)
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
) -> ScoreResult:
    """Estimate, check, align and score every device of ``session``.

    Args:
        session: the recording (:class:`Session`).
        method: the alignment method, a name of :data:`METHODS`.
        estimator: the estimator that turns raw-IMU devices into attitudes
            (:func:`imubench.estimators.available`); needed when a device is raw.
        params: the estimator's parameters.
        options: what the alignment holds, fits on and takes q_body from (:class:`AlignOptions`).
        mask: the reference samples to score (:func:`imubench.score.select_mask`).
        max_interval_s: device sample intervals longer than this are not interpolated, seconds.
        mask_unhealthy: leave the maskable spans the data-health checks find (:mod:`imubench.health`:
            saturation, repeated samples, reference glitches) out of the fit and the score; else they
            are only flagged.

    Returns:
        The :class:`~imubench.score.ScoreResult`; with a truth, each device also holds its errors
        with the true alignment and the alignment's own error; with ``options.fit_on``, its
        in-sample and held-out errors (``cross_validation``); each device's ``details`` is the
        method's own result.
    """
    spec = _method(method)
    _check_options(spec, options, session)
    estimated, raw = estimate_devices(session, estimator, params)
    truths = _true_alignments(session, estimated, required=spec.needs_truth)
    # with mask_unhealthy, the attitudes lose their unhealthy spans; methods that fit the raw sensors keep the
    # estimator's whole output beside them (they need the two on the same stamps; their acceptance test
    # watches the gyro fit)
    reference, attitudes, findings = check_health(session, estimated, raw, mask_unhealthy=mask_unhealthy)
    if options.held is not None:
        missing = [name for name in attitudes if name not in options.held]
        if missing:
            raise ImubenchError(f"the held alignments have none for device(s) {missing}")
    fit_reference = reference if options.fit_on is None else reference.subset(select_mask(reference, options.fit_on)[0])
    fits: dict[str, Fit] = {}
    if spec.fit is not None:
        for name, attitude in attitudes.items():
            device = estimated[name] if name in raw and (spec.needs_raw or spec.needs_rig) else attitude
            fits[name] = run_fit(spec, AlignRequest(
                name, fit_reference, device, raw.get(name), (truths or {}).get(name),
                (options.held or {}).get(name), options, session.latency_s.get(name),
            ))
    alignments = {name: f.alignment for name, f in fits.items()}
    reference, findings = _alignment_findings(reference, alignments, findings, mask_unhealthy)
    result = score(
        reference, attitudes, align=method, alignments=alignments, true_alignments=truths,
        mask=mask, max_interval_s=max_interval_s, attribution=session.attribution, health=findings,
    )
    devices = {name: dataclasses.replace(d, details=fits[name].details) if name in fits else d for name, d in result.devices.items()}
    result = dataclasses.replace(result, provenance=_provenance(session, spec, estimator, params, options, mask_unhealthy, raw))
    if spec.fit is None:
        devices = _synchronised_check(devices, session, raw)
    if spec.fitted:
        devices = _absolute(devices, session, reference, fit_reference, estimated, attitudes, raw, truths, options, mask,
                            max_interval_s)
    if options.fit_on is not None:
        devices = _cross_validate(devices, reference, attitudes, method, alignments, options.fit_on, mask, max_interval_s)
    return dataclasses.replace(result, devices=devices)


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


def check_health(session: Session, attitudes: Mapping[str, AttitudeSeries], raw: Mapping[str, ImuSeries], *,
                 mask_unhealthy: bool = False) -> tuple[AttitudeSeries, dict[str, AttitudeSeries], tuple[Finding, ...]]:
    """The data-health findings of every stream (:mod:`imubench.health`), after the readers' own; with
    ``mask_unhealthy``, the reference and the attitudes without their maskable spans (a raw device's
    spans mask its estimated attitude for :data:`~imubench.health.SETTLE_S` more, while its filter
    recovers). Returns the reference and attitudes to use, and the findings (``masked`` set)."""
    from imubench import health

    findings = list(session.findings) + health.check_attitude(session.reference, "reference", reference=True)
    for name, att in attitudes.items():
        if name in raw:
            findings += health.check_imu(raw[name], f"{name} (raw)")
            findings += health.check_units(raw[name], session.reference, f"{name} (raw)")
        findings += health.check_attitude(att, name)
    if not mask_unhealthy:
        return session.reference, dict(attitudes), tuple(findings)
    masked_streams = set()
    reference, n = health.mask_attitude(session.reference, health.spans_of(findings, "reference"))
    if n:
        masked_streams.add("reference")
    out = {}
    for name, att in attitudes.items():
        att, n_own = health.mask_attitude(att, health.spans_of(findings, name))
        att, n_raw = health.mask_attitude(att, health.spans_of(findings, f"{name} (raw)"), settle_s=health.SETTLE_S)
        masked_streams |= {name} if n_own else set()
        masked_streams |= {f"{name} (raw)"} if n_raw else set()
        out[name] = att
    findings = [dataclasses.replace(f, masked=f.maskable and f.stream in masked_streams) for f in findings]
    return reference, out, tuple(findings)


#: Failures of the raw-gyro check that say the inputs are wrong (not that the fit is weak): they fail a fitted
#: alignment of the same device too (:func:`imubench.sync.physics.rate_mismatch`, :func:`imubench.sync.accept`).
GROSS_ERRORS = ("rates_mirrored", "rates_disagree", "gyro_residual", "peak_correlation")
#: What the physics beside a fitted method says of the field: a fit of a magnetic estimator then absorbs a moving heading.
MAGNETIC = ("field_disturbed", "hard_iron_changed", "frames_disagree")


def _synchronised_check(devices: dict, session: Session, raw: Mapping[str, ImuSeries]) -> dict:
    """With ``--method none`` (nothing fitted), each raw device's gyro against the reference as they are: a gross
    mistake (quaternion order, conjugation, a gyro axis swapped; :func:`~imubench.sync.physics.rate_mismatch`)
    fails the device (its score is then ``unreliable``), with the identity alignment ``none`` assumes."""
    from imubench.sync.physics import synchronised_rates_check

    out = dict(devices)
    for name, imu in raw.items():
        failure = synchronised_rates_check(session.reference, imu)
        if failure:
            out[name] = dataclasses.replace(devices[name], alignment=Alignment(
                [1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, "none", status="failed", failure=failure,
                diagnostics={"observable": True, "assumed": "synchronised and aligned (--method none)"}))
    return out


def _alignment_findings(reference: AttitudeSeries, alignments: Mapping[str, Alignment], findings: tuple[Finding, ...],
                        mask_unhealthy: bool) -> tuple[AttitudeSeries, tuple[Finding, ...]]:
    """The findings the alignments made (:func:`imubench.health.from_alignment`: reference spans that turn
    otherwise than the gyro, a disturbed field), after the others; with ``mask_unhealthy`` the reference
    without those spans (they are reference times), so that the score leaves them out."""
    from imubench import health

    found = [f for name, al in alignments.items() for f in health.from_alignment(name, al.diagnostics, reference)]
    if not found:
        return reference, findings
    if mask_unhealthy:
        spans = np.concatenate([f.all_spans for f in found])
        reference, n = health.mask_attitude(reference, spans)
        found = [dataclasses.replace(f, masked=bool(n)) for f in found]
    return reference, tuple(findings) + tuple(found)


def _absolute(devices: dict, session: Session, reference: AttitudeSeries, fit_reference: AttitudeSeries,
              estimated: Mapping[str, AttitudeSeries], attitudes: Mapping[str, AttitudeSeries], raw: Mapping[str, ImuSeries],
              truths: Mapping[str, Alignment] | None, options: AlignOptions, mask: MaskSpec, max_interval_s: float) -> dict:
    """Beside each fitted alignment, the device scored with one that takes nothing from its output: the
    rig's (with ``options.rig``), else physics (a raw device); the fitted score is alignment-invariant,
    the absolute one is the error, and the mean rotation between the two aligned attitudes is the mean
    error the fit absorbed. Where there is none (an attitude-only device without a rig, or physics failing), why."""
    out = {}
    for name, dev in devices.items():
        method = "rig" if options.rig is not None and name in options.rig.devices else "physics" if name in raw else None
        if method is None:
            out[name] = dataclasses.replace(dev, absolute={"method": None, "unavailable": "an attitude-only device: give a rig "
                                                            "calibration (--rig RIG.json, imubench calibrate) for its absolute score"})
            continue
        request = AlignRequest(name, fit_reference, estimated[name] if name in raw else attitudes[name], raw.get(name), (truths or {}).get(name), None,
                               dataclasses.replace(options, settings=None, body_from="attitude", held=None),
                               session.latency_s.get(name))
        try:
            al = run_fit(METHODS[method], request).alignment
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
                           max_interval_s=max_interval_s).devices[name]
        except ImubenchError as err:
            out[name] = dataclasses.replace(dev, absolute={"method": method, "unavailable": err.message})
            continue
        # the mean rotation from the absolute to the fitted aligned attitude: the fit's absorbed mean error (the
        # angle between the two q_world when the q_body agree, and defined when a single-axis split is open)
        _, i, j = np.intersect1d(dev.samples.t_s, scored.samples.t_s, return_indices=True)
        between = rot.multiply(dev.samples.q_dev_wxyz[i], rot.conjugate(scored.samples.q_dev_wxyz[j]))
        absorbed = float(np.degrees(rot.angle(rot.mean_rotation(between))))
        out[name] = dataclasses.replace(dev, absolute={
            "method": method, **scored.errors.as_dict(),
            "absorbed_mean_error_deg": absorbed,
            "absorbed_total_deg": scored.errors.total_rmse_deg - dev.errors.total_rmse_deg,
            "alignment": al.as_dict(),
        })
    return out


def _cross_validate(devices: dict, reference: AttitudeSeries, attitudes: Mapping[str, AttitudeSeries], method: str,
                    alignments: Mapping[str, Alignment], fit_on: Sequence[tuple[float, float]], mask: MaskSpec,
                    max_interval_s: float) -> dict:
    """Errors inside the fit interval (in-sample) and outside it (held out), beside the whole score."""
    inside = select_mask(reference, fit_on)[0]
    base = select_mask(reference, mask)[0]
    per = {}
    for label, sel in (("in_sample", base & inside), ("held_out", base & ~inside)):
        if not sel.any():
            raise ImubenchError(f"--fit-on leaves no {label.replace('_', '-')} reference sample to score")
        sub = score(reference.subset(sel), attitudes, align=method, alignments=alignments, max_interval_s=max_interval_s)
        per[label] = {name: d.errors.as_dict() for name, d in sub.devices.items()}
    return {
        name: dataclasses.replace(d, cross_validation={"fit_on_s": [list(iv) for iv in fit_on],
                                                       "in_sample": per["in_sample"][name], "held_out": per["held_out"][name]})
        for name, d in devices.items()
    }


#: An attitude-only device's q_body is measured where the rig turns slower than this (rad/s): a filter's
#: dynamic errors (lag, tilt from an accelerometer that feels the swings) are smallest there.
SLOW_RATE_RAD_S = 0.5
MIN_SLOW_SAMPLES = 20


def _body_where_slow(reference: AttitudeSeries, device: AttitudeSeries, q_world: Any, fit: Alignment) -> tuple[Any, float, int]:
    """``q_body`` of an attitude-only device with ``q_world`` held, from its samples where the rig turns slowly
    (on ``fit``'s clock): the mean of ``(q_world q_dev)^-1 q_ref`` there, its RMS spread as the 1-sigma;
    (None, NaN, n) with too few such samples."""
    from imubench.core.resample import slerp_or_nan
    from imubench.sync.fast import rate_magnitude_at

    t_ref = fit.reference_time(device.t_s)
    q_ref = slerp_or_nan(reference, t_ref, 0.25)
    slow = np.isfinite(q_ref).all(axis=1) & (rate_magnitude_at(reference, t_ref) < SLOW_RATE_RAD_S)
    n = int(slow.sum())
    if n < MIN_SLOW_SAMPLES:
        return None, float("nan"), n
    b = rot.multiply(rot.conjugate(rot.multiply(q_world, device.q_wxyz[slow])), q_ref[slow])
    mean = rot.mean_rotation(b)
    return mean, float(np.degrees(np.sqrt(np.mean(rot.angle_between(b, mean) ** 2)))), n


def calibrate(session: Session, *, settings: Any = None) -> Rig:
    """A rig calibration from ``session``, a rotation-rich recording of the rig (trial B): each raw device's
    ``q_body`` and the field by physics, the rig's north from the raw devices' magnetometers; each
    attitude-only device's ``q_world`` from the rig's vertical and north in its declared earth
    convention and its ``q_body``, with that held, from its samples where the rig turns slowly (on the fast
method's clock), where a filter's dynamic errors are smallest.
    ``settings`` are the physics method's (:class:`~imubench.sync.physics.PhysicsSettings`)."""
    from imubench.sync.physics import PhysicsSettings, measure_physics

    physics_settings = settings or PhysicsSettings()
    reference = session.reference
    devices: dict[str, RigDevice] = {}
    fields, norths, diagnostics = [], [], {}
    for name, recorded in session.devices.items():
        if not isinstance(recorded, ImuSeries):
            continue
        m = measure_physics(_shift(reference, _time_base(reference)), _shift(recorded, _time_base(recorded)), physics_settings,
                            latency_s=session.latency_s.get(name))
        if m.single_axis:
            raise ImubenchError("this recording turns about one axis: calibrate the rig on a free-rotation recording "
                                "(trial B), where every rotation and the field are seen from every side", source=recorded.source)
        if m.body_failure or m.field_failure:
            raise ImubenchError(f"device {name!r}: this recording cannot calibrate a rig: " + "; ".join(m.body_failure + m.field_failure)
                                + " (calibrate on an undisturbed recording that turns the rig through every axis)", source=recorded.source)
        devices[name] = RigDevice("raw-imu", recorded.frame, m.q_body, m.body_deg, method="physics")
        diagnostics[name] = {k: m.diagnostics.get(k) for k in ("field_world_uT", "hard_iron_uT", "gyro_bias_rad_s", "gyro_to_mag_frame_deg",
                                                            "gravity_to_vertical_deg", "mag_residual_rms_uT", "gyro_residual_rms_rad_s")}
        diagnostics[name]["flags"] = list(m.flags)
        if m.field_world_uT is not None:
            fields.append(m.field_world_uT)
            norths.append(m.north_deg)
    if not fields:
        raise ImubenchError("a rig calibration needs a raw device with a magnetometer (--filter keeps raw devices) to measure north")
    field = np.mean(fields, axis=0)
    north = float(np.sqrt(np.mean(np.square(norths))) / np.sqrt(len(norths)))
    rig = Rig(reference.parent, reference.child, field, np.array([0.0, 0.0, 1.0]), north, {}, reference.source)
    for name, recorded in session.devices.items():
        if isinstance(recorded, ImuSeries):
            continue
        q_world = rig.q_world(recorded.parent)
        if q_world is None:
            raise ImubenchError(f"device {name!r}: its earth frame {recorded.parent!r} names no convention (enu, ned, nwu), so the "
                                "rig's north cannot place it", source=recorded.source)
        held = Alignment(q_world, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, "rig")
        fit = run_fit(METHODS["fast"], AlignRequest(name, reference, recorded, None, None, held, AlignOptions(hold="world"))).alignment
        q_body, body_deg, n_slow = _body_where_slow(reference, recorded, q_world, fit)
        devices[name] = RigDevice("attitude", recorded.child, q_body if q_body is not None else fit.q_body, body_deg, earth=recorded.parent,
                                  method=f"q_world from the rig; q_body on {n_slow} slow samples" if q_body is not None
                                  else "q_world from the rig; q_body fitted (fast)")
        diagnostics[name] = {"residual_rms_deg": fit.diagnostics.get("residual_rms_deg"), "slow_samples": n_slow,
                             "flags": list(fit.flags) + ([] if q_body is not None else [
                                 f"few_slow_samples: {n_slow} samples under {SLOW_RATE_RAD_S} rad/s, q_body fitted on every sample "
                                 "(it takes up part of the device's dynamic error)"])}
    return dataclasses.replace(rig, devices=devices, diagnostics=diagnostics)
