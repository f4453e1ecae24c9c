"""Alignment methods behind one registry: what a method gets for one device, what it returns, what it accepts,
and how it is run.

A method is one :class:`AlignMethod`: a name, a one-line summary (the command line's help), the
function from an :class:`AlignRequest` (one device) to a :class:`Fit`, and what it accepts (held
rotations, part of the reference, raw data, a rig). The built-in ones sit beside their algorithms
(``METHOD`` in :mod:`~imubench.sync.fast`, :mod:`~imubench.sync.ga_dtw`, :mod:`~imubench.sync.physics`,
:mod:`~imubench.sync.calibrate`; ``none`` and ``truth`` here) and are named in :data:`BUILTIN`; another package
adds one with an entry point of group ``imubench.methods`` that names its :class:`AlignMethod`::

    [project.entry-points."imubench.methods"]
    mymethod = "mypackage.sync:METHOD"

:func:`run_fit` runs a method on one device (times re-based, the acceptance test applied);
:func:`check_options` says what a method does not accept, never ignoring it. Pure numpy; no I/O.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.registry import Registry
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.alignment import Acceptance, Alignment, accept
from imubench.sync.rig import Rig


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
    GA+DTW's warp path for figures) or None. Details that carry times give them back on the recording's
    own times through ``details.on_original_times(ref_base_s, dev_base_s, alignment)`` (:func:`run_fit`)."""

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
        settings_type: the type of its settings (:attr:`AlignOptions.settings`), None if it takes none.
        centred: the method gets every time less a whole second near the start of its clock
            (:func:`run_fit`; its alignment is moved back), so epoch timestamps fit as well as
            zero-based ones; off, it gets the times as recorded.
        threads: its fits of several devices may run at once, a thread each (:func:`imubench.core.threads.in_threads`):
            numpy work that keeps no state and calls no parallel numba kernel (off for a method an entry point adds,
            unless it says so).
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
    settings_type: type | None = None
    threads: bool = False


#: The built-in alignment methods: name -> the module attribute that holds its :class:`AlignMethod`.
BUILTIN: dict[str, str] = {
    "none": "imubench.sync.methods:NONE",
    "truth": "imubench.sync.methods:TRUTH",
    "fast": "imubench.sync.fast:METHOD",
    "ga-dtw": "imubench.sync.ga_dtw:METHOD",
    "physics": "imubench.sync.physics:METHOD",
    "rig": "imubench.sync.calibrate:METHOD",
}
ENTRY_POINT_GROUP = "imubench.methods"
#: The alignment methods by name (built-in, then entry points; :func:`register` adds one in this process).
METHODS: Registry[AlignMethod] = Registry(ENTRY_POINT_GROUP, BUILTIN, "alignment method", AlignMethod)


def register(method: AlignMethod) -> AlignMethod:
    """Add an alignment method to :data:`METHODS` in this process (a name is registered once); a package
    does it with an entry point instead."""
    return METHODS.add(method.name, method)


def get(name: str) -> AlignMethod:
    """The alignment method called ``name``; an error lists the names there are."""
    return METHODS.get_or_raise(name)


def scoring_kind(name: str) -> str:
    """What a score made with the method called ``name`` is: ``"fitted"`` (its rotations fitted to the estimator's
    output, which absorbs the mean error), ``"absolute"`` (nothing taken from the output: physics, the rig),
    ``"given"`` (``none``: the devices as they are) or ``"truth"`` (a simulation's true alignment). A name that
    is not registered (a result from a plugin not installed here) is taken as fitted: no claim of absoluteness."""
    if name in ("none", "truth"):
        return {"none": "given", "truth": "truth"}[name]
    return "absolute" if name in METHODS and not METHODS[name].fitted else "fitted"


def settings_of(request: AlignRequest, kind: type) -> Any:
    """The method's settings in ``request`` (:attr:`AlignOptions.settings`; :func:`run_fit` has checked them against
    :attr:`AlignMethod.settings_type`), or ``kind()`` when none are given."""
    return request.options.settings if request.options.settings is not None else kind()


def _check_settings(method: AlignMethod, options: AlignOptions) -> None:
    if options.settings is not None and (method.settings_type is None or not isinstance(options.settings, method.settings_type)):
        wanted = method.settings_type.__name__ if method.settings_type is not None else "no settings"
        raise ImubenchError(f"expected {wanted} as the settings of method {method.name!r}, got {type(options.settings).__name__}")


def _fit_truth(request: AlignRequest) -> Fit:
    if request.truth is None:
        raise ImubenchError(f"the truth has no alignment for device {request.name!r}")
    return Fit(request.truth)


#: ``none``: the files are scored as they are (no fit).
NONE = AlignMethod("none", "the files are already synchronised and aligned", None)
#: ``truth``: a simulated recording's true alignment.
TRUTH = AlignMethod("truth", "a simulated recording's true clock and frames", _fit_truth, needs_truth=True, threads=True)


def time_base(series: AttitudeSeries | ImuSeries) -> float:
    """A whole second near the start of ``series``: its times are fitted relative to it."""
    return float(np.floor(series.t_s[0]))


def shifted(series: Any, dt: float) -> Any:
    """``series`` (an attitude or raw series, or None) with ``dt`` seconds taken off its times (and its gaps')."""
    if series is None or dt == 0.0:
        return series
    if isinstance(series, AttitudeSeries):
        return dataclasses.replace(series, t_s=series.t_s - dt, gap_t_s=series.gap_t_s - dt)
    return dataclasses.replace(series, t_s=series.t_s - dt)


def rebased(al: Alignment | None, ref_base: float, dev_base: float, *, back: bool = False) -> Alignment | None:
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
    _check_settings(method, request.options)
    r0, d0 = (time_base(request.reference), time_base(request.device)) if method.centred else (0.0, 0.0)
    centred = dataclasses.replace(
        request, reference=shifted(request.reference, r0), device=shifted(request.device, d0), raw=shifted(request.raw, d0),
        truth=rebased(request.truth, r0, d0), held=rebased(request.held, r0, d0),
    )
    fit = method.fit(centred)
    al = rebased(fit.alignment, r0, d0, back=True)
    if (r0 or d0) and hasattr(fit.details, "on_original_times"):
        fit = dataclasses.replace(fit, details=fit.details.on_original_times(r0, d0, al))
    held = request.held is not None and request.options.hold == "both"
    interval = float(np.median(np.diff(request.device.t_s))) if len(request.device) > 1 else 0.0
    return dataclasses.replace(fit, alignment=accept(al, interval, rotations_fitted=method.fitted and not held,
                                                     settings=request.options.acceptance))


def check_options(method: AlignMethod, options: AlignOptions, devices: Mapping[str, AttitudeSeries | ImuSeries],
                  reference: AttitudeSeries, has_truth: bool) -> None:
    """What ``method`` does not accept of ``options`` for these ``devices`` (raw or attitude) and ``reference``
    (``has_truth``: a simulated recording's), as an error naming it; nothing is ignored."""
    _check_settings(method, options)
    if options.hold not in ("both", "body", "world"):
        raise ImubenchError(f"hold: expected 'both', 'body' or 'world', got {options.hold!r}")
    if options.body_from not in ("attitude", "gyro"):
        raise ImubenchError(f"body_from: expected 'attitude' or 'gyro', got {options.body_from!r}")
    if options.held is not None and not method.holds:
        raise ImubenchError(f"held rotations (held) need a method that estimates this recording's clock: "
                            f"{', '.join(m.name for m in METHODS.values() if m.holds)}; not {method.name!r}", option="method")
    if options.fit_on is not None:
        if not method.fits_part:
            raise ImubenchError(f"fit_on needs a method that fits an alignment: "
                                f"{', '.join(m.name for m in METHODS.values() if m.fits_part)}; not {method.name!r}", option="method")
        if isinstance(options.fit_on, str):
            raise ImubenchError(f"fit_on takes (start, end) intervals in seconds (START:END), got {options.fit_on!r}", option="fit_on")
    if options.body_from == "gyro":
        if not method.uses_gyro:
            raise ImubenchError(f"body_from gyro needs a method that uses it: "
                                f"{', '.join(m.name for m in METHODS.values() if m.uses_gyro)}; not {method.name!r}", option="method")
        if not any(isinstance(d, ImuSeries) for d in devices.values()):
            raise ImubenchError("body_from gyro needs raw-IMU devices (a recording folder's, or raw files) and an estimator",
                                option="estimator")
    if method.needs_raw:
        cooked = [name for name, d in devices.items() if not isinstance(d, ImuSeries)]
        if cooked:
            raise ImubenchError(f"the method {method.name} needs raw IMU data, and device(s) {cooked} give an attitude only: "
                                "score them with the method fast (or leave them out)", option="method")
    if method.needs_rig:
        if options.rig is None:
            raise ImubenchError(f"the method {method.name} needs a rig calibration (imubench calibrate makes one)", option="rig")
        options.rig.check((reference.parent, reference.child), {
            name: ("raw-imu" if isinstance(d, ImuSeries) else "attitude", d.frame if isinstance(d, ImuSeries) else d.child)
            for name, d in devices.items()})
    elif options.rig is not None and not method.fitted:
        raise ImubenchError(f"a rig calibration goes with the method rig, or beside a fitted method (fast, ga-dtw), "
                            f"not {method.name!r}", option="method")
    if method.needs_truth and not has_truth:
        raise ImubenchError(f"the method {method.name} needs a simulated recording folder (with truth.json)", option="method")
