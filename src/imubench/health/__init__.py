"""Data-health checks: what in a recording makes a score wrong without any reader noticing (pure numpy).

Each check (a :class:`Check`: an id, the kinds of stream it looks at, its documented thresholds, one
function) looks at one stream and returns :class:`Finding` s, each with its counts and the time spans
concerned (on the stream's own clock). The checks are the registry :data:`CHECKS`: the built-in ones
in :mod:`imubench.health.checks` (:data:`BUILTIN`), then those other packages add through the
entry-point group ``imubench.checks``; :func:`check_streams` runs every one on every stream of its
kinds, in the registry's order:

==============  =====================================================================  ========
check           finds                                                                  maskable
==============  =====================================================================  ========
``saturation``  raw samples stuck at the extreme of an axis, in two or more runs (or    yes
                one long one) several times the axis's typical run of equal values
``repeated``    raw rows or attitudes identical to the previous one, 5 or more in a     yes
                row (a stuck sensor, a frozen filter, a re-sent packet)
``gap``         intervals over 10 times the median (and over 50 ms)                     no
``clock_jump``  intervals over 1 s and over 100 times the median                        no
``magnitude``   an accelerometer norm at rest off gravity, a field outside 15-100 uT    no
``units``       a gyro whose rates are 57 times (or 1/57) the reference's: deg/s        no
``glitch``      reference steps no rigid body makes (over ``MAX_RIGID_RATE_RAD_S``     yes
                between frames: marker swaps, a flipped fit), and frames whose markers
                miss the rigid layout (``imubench.core.markers.MAX_FIT_RESIDUAL_M``)
``truncated``   a file that ends inside its last line (cut short)                       no
``gap_filled``  reference frames whose every marker moves as one cubic (fourth           yes
                differences at noise-free zero): spans a mocap system filled by a spline
``reference_    (after the alignment, physics or rig) reference spans that turn         yes
rate``          otherwise than the gyro: gap-filled mocap, marker swaps
``magnetic_     (after the alignment) spans where the field is not the recording's      yes
disturbance``   fixed field: a magnet or iron near the path or on the device
``reference_    a dataset whose synchronisation is known to be off (BROAD: 1/240 s)     no
clock``
==============  =====================================================================  ========

``reference_rate`` and ``magnetic_disturbance`` look at the alignments (the physics or rig alignment's
spans, kind ``alignment``, :func:`alignment_findings`), on the reference's clock; ``truncated`` and
``reference_clock`` are the readers' own (``Recording.metadata["findings"]``: a file cut short, BROAD's
known clock offset), and ``units`` of an angle stream too.

A check refuses (``ImubenchError``) only where the data cannot be what the format says (the
readers do that); here everything is real data that may be unusable: it is flagged, and with
``mask_unhealthy`` the maskable spans are left out of the fit and the
score (:func:`mask_attitude`). Nothing flagged is scored silently: the result lists it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.registry import Registry
from imubench.core.series import AttitudeSeries, ImuSeries

#: After a raw span is unhealthy, the attitude estimated from it is masked this much longer
#: (a filter needs time to recover from a saturated gyro), seconds.
SETTLE_S = 1.0
#: The spans listed per finding (the count covers all).
MAX_SPANS = 20


#: The kinds of stream a check looks at: a device's raw IMU data (``NAME (raw)``), a device's attitude, the
#: reference attitude, and (after the alignment) a device's alignment diagnostics.
KINDS = ("raw", "attitude", "reference", "alignment")


@dataclass(frozen=True)
class Target:
    """What a check looks at.

    Attributes:
        kind: one of :data:`KINDS`.
        stream: the stream's name in the findings (``reference``, ``NAME``, ``NAME (raw)``).
        series: the :class:`~imubench.core.series.ImuSeries` (``raw``), the
            :class:`~imubench.core.series.AttitudeSeries` (``attitude``, ``reference``), or the alignment's
            diagnostics mapping (``alignment``).
        reference: the session's reference attitude ``q_refworld_refbody`` (every check may compare with it).
        device: the device's name ("" for the reference).
    """

    kind: str
    stream: str
    series: Any
    reference: AttitudeSeries
    device: str = ""


@dataclass(frozen=True, kw_only=True)
class Check:
    """A data-health check.

    Attributes:
        id: the name its findings carry (``Finding.check``), e.g. ``saturation``.
        kinds: the kinds of stream it looks at (:data:`KINDS`).
        run: target -> its findings (empty: healthy).
        maskable: its findings' spans can be left out (``mask_unhealthy``).
        thresholds: the numbers it decides by, named with their units (the documentation shows them).
        summary: what it finds, in one line.
    """

    id: str
    kinds: tuple[str, ...]
    run: Callable[[Target], list[Finding]]
    maskable: bool = False
    thresholds: Mapping[str, Any] = field(default_factory=dict)
    summary: str = ""

    def __post_init__(self) -> None:
        unknown = [k for k in self.kinds if k not in KINDS]
        if unknown or not self.kinds:
            raise ImubenchError(f"check {self.id!r}: kinds {list(self.kinds)}: expected some of {list(KINDS)}")


#: The built-in checks: id -> the attribute of :mod:`imubench.health.checks` that holds it, in the order they run.
BUILTIN: dict[str, str] = {name: f"imubench.health.checks:{name.upper()}" for name in (
    "saturation", "repeated", "clock_jump", "gap", "jitter", "magnitude", "glitch", "rigid_fit", "gap_filled", "units",
    "reference_rate", "magnetic_disturbance")}
ENTRY_POINT_GROUP = "imubench.checks"
#: The health checks by id (built-in, then entry points').
CHECKS: Registry[Check] = Registry(ENTRY_POINT_GROUP, BUILTIN, "health check", Check, key="id")


def run_checks(target: Target) -> list[Finding]:
    """Every check of :data:`CHECKS` that looks at ``target.kind``, in order, on ``target``."""
    out: list[Finding] = []
    for name in CHECKS:
        check = CHECKS[name]
        if target.kind in check.kinds:
            out += check.run(target)
    return out


@dataclass(frozen=True)
class Finding:
    """One health problem of one stream.

    Attributes:
        stream: the stream: ``reference``, a device name, or ``NAME (raw)`` for its raw IMU data.
        check: the check's name (the table of :mod:`imubench.health`).
        message: what was found, with the figures, for a person.
        count: the samples concerned.
        n_samples: the stream's samples.
        spans_s: the first :data:`MAX_SPANS` time spans ``(start, end)`` concerned, seconds on ``clock``.
        clock: the clock of ``spans_s``.
        maskable: the spans can be left out (``mask_unhealthy``).
        masked: they were.
    """

    stream: str
    check: str
    message: str
    count: int
    n_samples: int
    spans_s: tuple[tuple[float, float], ...] = ()
    clock: str = ""
    maskable: bool = False
    masked: bool = False
    all_spans: NDArray[np.float64] | None = dataclasses.field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict[str, Any]:
        return {"stream": self.stream, "check": self.check, "message": self.message, "count": self.count,
                "n_samples": self.n_samples, "spans_s": [list(s) for s in self.spans_s], "clock": self.clock,
                "maskable": self.maskable, "masked": self.masked}

    def line(self) -> str:
        """One line for the terminal."""
        where = ""
        if self.spans_s:
            n = len(self.all_spans) if self.all_spans is not None else len(self.spans_s)
            where = f"; {n} span(s), the first at {self.spans_s[0][0]:.3f}-{self.spans_s[0][1]:.3f} s"
        state = " [masked]" if self.masked else " [maskable]" if self.maskable else ""
        return f"{self.stream}: {self.check}: {self.message}{where}{state}"


def finding_of_runs(stream: str, check: str, message: str, t: NDArray[np.float64], runs: NDArray[np.int64], clock: str,
                    maskable: bool) -> Finding:
    """A finding over the sample ``runs`` (``(start, stop)`` index pairs) of a stream sampled at ``t`` (seconds)."""
    spans = np.column_stack([t[runs[:, 0]], t[runs[:, 1] - 1]]) if len(runs) else np.empty((0, 2))
    count = int((runs[:, 1] - runs[:, 0]).sum()) if len(runs) else 0
    return Finding(stream, check, message, count, len(t), tuple((float(a), float(b)) for a, b in spans[:MAX_SPANS]), clock,
                   maskable, all_spans=spans)


def finding_of_spans(stream: str, check: str, message: str, spans: NDArray[np.float64], reference: AttitudeSeries) -> Finding:
    """A maskable finding over time ``spans`` (``(K, 2)`` seconds of ``reference``'s clock), its count the reference samples in them."""
    t = reference.t_s
    count = int(sum(((t >= a) & (t <= b)).sum() for a, b in spans))
    total = float(np.sum(spans[:, 1] - spans[:, 0]))
    return Finding(stream, check, f"{message} ({len(spans)} span(s), {total:.1f} s)", count, len(t),
                   tuple((float(a), float(b)) for a, b in spans[:MAX_SPANS]), reference.clock, True, all_spans=spans)


def spans_of(findings: Sequence[Finding], stream: str) -> NDArray[np.float64]:
    """Every maskable span of ``stream``'s findings, ``(K, 2)`` seconds."""
    spans = [f.all_spans for f in findings if f.stream == stream and f.maskable and f.all_spans is not None and len(f.all_spans)]
    return np.concatenate(spans) if spans else np.empty((0, 2))


def mask_attitude(att: AttitudeSeries, spans: NDArray[np.float64], *, settle_s: float = 0.0) -> tuple[AttitudeSeries, int]:
    """``att`` without its samples inside ``spans`` (each extended by ``settle_s`` after its end), which
    become gaps (never interpolated across); and how many were removed."""
    if not len(spans):
        return att, 0
    t = att.t_s
    bad = np.zeros(len(t), dtype=bool)
    for start, end in spans:
        bad |= (t >= start) & (t <= end + settle_s)
    if not bad.any():
        return att, 0
    if bad.all():
        return att, 0  # nothing would be left: flagged, not masked (the caller reports it)
    kept = att.subset(~bad)
    return dataclasses.replace(kept, gap_t_s=np.concatenate([att.gap_t_s, t[bad]])), int(bad.sum())


def check_streams(reference: AttitudeSeries, attitudes: Mapping[str, AttitudeSeries], raw: Mapping[str, ImuSeries],
                  found: Sequence[Finding] = (), *, mask_unhealthy: bool = False
                  ) -> tuple[AttitudeSeries, dict[str, AttitudeSeries], tuple[Finding, ...]]:
    """The data-health findings of every stream, after ``found`` (the readers' own); with
    ``mask_unhealthy``, the reference and the attitudes without their maskable spans (a raw device's
    spans mask its estimated attitude for :data:`SETTLE_S` more, while its filter
    recovers). Returns the reference and attitudes to use, and the findings (``masked`` set)."""
    findings = list(found) + run_checks(Target("reference", "reference", reference, reference))
    for name, att in attitudes.items():
        if name in raw:
            findings += run_checks(Target("raw", f"{name} (raw)", raw[name], reference, name))
        findings += run_checks(Target("attitude", name, att, reference, name))
    if not mask_unhealthy:
        return reference, dict(attitudes), tuple(findings)
    masked_streams = set()
    reference, n = mask_attitude(reference, spans_of(findings, "reference"))
    if n:
        masked_streams.add("reference")
    out = {}
    for name, att in attitudes.items():
        att, n_own = mask_attitude(att, spans_of(findings, name))
        att, n_raw = mask_attitude(att, spans_of(findings, f"{name} (raw)"), settle_s=SETTLE_S)
        masked_streams |= {name} if n_own else set()
        masked_streams |= {f"{name} (raw)"} if n_raw else set()
        out[name] = att
    findings = [dataclasses.replace(f, masked=f.maskable and f.stream in masked_streams) for f in findings]
    return reference, out, tuple(findings)


def alignment_findings(reference: AttitudeSeries, alignments: Mapping[str, Any], findings: tuple[Finding, ...],
                        mask_unhealthy: bool) -> tuple[AttitudeSeries, tuple[Finding, ...]]:
    """The findings the alignments made (the checks of kind ``alignment``: reference spans
    that turn otherwise than the gyro, a disturbed field), after the others; with ``mask_unhealthy`` the reference
    without those spans (they are reference times), so that the score leaves them out."""
    found = [f for name, al in alignments.items() for f in run_checks(Target("alignment", name, al.diagnostics, reference, name))]
    if not found:
        return reference, findings
    if mask_unhealthy:
        spans = np.concatenate([f.all_spans for f in found])
        reference, n = mask_attitude(reference, spans)
        found = [dataclasses.replace(f, masked=bool(n)) for f in found]
    return reference, tuple(findings) + tuple(found)


__all__ = ["BUILTIN", "CHECKS", "ENTRY_POINT_GROUP", "KINDS", "MAX_SPANS", "SETTLE_S", "Check", "Finding", "Target", "alignment_findings",
           "check_streams", "finding_of_runs", "finding_of_spans", "mask_attitude", "run_checks", "spans_of"]
