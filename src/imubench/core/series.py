"""Data types: attitude, raw IMU and marker series, and recordings of several streams.

All are frozen dataclasses that validate shapes and units on construction and hold
read-only copies of their arrays, so a series cannot change after it was checked.
Timestamps are seconds on the series' own ``clock`` (streams recorded on different
computers have different clocks); they must be finite and strictly increasing.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Union

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.rotations import continuous, normalized

FloatArray = NDArray[np.float64]

#: Standard gravity, m/s^2 (used only for plausibility checks of units).
STANDARD_GRAVITY = 9.80665
#: Plausibility limits per axis: beyond these a value is a unit mistake or a damaged file.
MAX_GYR_RAD_S = 100.0  # 5730 deg/s
MAX_ACC_M_S2 = 5000.0  # about 500 g
MAX_MAG_UT = 1e5  # 1 T
#: The magnetometer units a raw IMU stream can declare (:class:`ImuSeries`): microtesla, or arbitrary (only its
#: direction is kept: it is scaled to a median norm of :data:`NOMINAL_FIELD_UT`).
MAG_UNITS = ("uT", "arbitrary")
#: The median norm an arbitrary-unit magnetometer is scaled to, "microtesla" (a mid-latitude earth field): the
#: checks and fits written in microtesla (the physics method's hard-iron prior, its residuals) then read it as a
#: field of that strength, relative to its own median.
NOMINAL_FIELD_UT = 50.0
_MAG_UNITS: contextvars.ContextVar[str] = contextvars.ContextVar("imubench_mag_units", default="uT")


@contextlib.contextmanager
def magnetometer_units(units: str | None) -> Iterator[None]:
    """Raw IMU streams made inside take their magnetometer in ``units`` (:data:`MAG_UNITS`; None: as declared by the
    file, else microtesla): how a manifest's or a caller's ``mag_units`` reach any reader."""
    if units is None:
        yield
        return
    if units not in MAG_UNITS:
        raise ImubenchError(f"magnetometer units: expected one of {', '.join(MAG_UNITS)}, got {units!r}")
    token = _MAG_UNITS.set(units)
    try:
        yield
    finally:
        _MAG_UNITS.reset(token)


#: Timestamps are seconds within this of 0: Unix time until the year 2286, or time from a start.
MAX_TIME_S = 1e10


def _frozen(array: Any, dtype: type = float) -> NDArray[Any]:
    out = np.array(array, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


def _first(mask: NDArray[np.bool_]) -> int:
    return int(np.argmax(mask.reshape(len(mask), -1).any(axis=1)))


def check_timestamps(t_s: Any, source: str, *, min_samples: int = 1) -> NDArray[np.float64]:
    """Validated copy of a timestamp vector: 1-D, finite, strictly increasing, seconds."""
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1:
        raise ImubenchError(f"expected a 1-D vector of timestamps in seconds, got shape {t.shape}", source=source)
    if len(t) < min_samples:
        raise ImubenchError(f"expected at least {min_samples} samples, got {len(t)}", source=source)
    finite = np.isfinite(t)
    if not finite.all():
        raise ImubenchError(f"expected a finite timestamp, got {t[~finite][0]}", source=source, sample=_first(~finite))
    far = np.abs(t) > MAX_TIME_S
    if far.any():
        raise ImubenchError(f"expected a time in seconds within +-{MAX_TIME_S:g} (Unix time, or from a start), got {t[far][0]:.6g}"
                            " (milliseconds or nanoseconds given as seconds?)", source=source, sample=_first(far))
    steps = np.diff(t)
    if len(steps) and not (steps > 0).all():
        k = int(np.argmax(~(steps > 0))) + 1
        kind = "duplicated" if steps[k - 1] == 0 else "decreasing"
        raise ImubenchError(
            f"expected strictly increasing timestamps, got {kind} time {float(t[k])!r} s after {float(t[k - 1])!r} s",
            source=source,
            sample=k,
        )
    return _frozen(t)


#: A quaternion as a file holds it (rounded to a few digits, a mocap export's own interpolation) may be this far
#: from a unit norm and be read as the rotation it points to, normalised, with a finding; further it is no rotation.
RECORDED_NORM_TOLERANCE = 0.1


def as_recorded_stamps(t_s: Any) -> tuple[NDArray[np.intp], list[dict[str, str]]]:
    """What a file's stamps (``t_s``, seconds, in file order) keep before they make a series: each sample whose stamp
    repeats the one before it is dropped (the first of each kept), with a finding naming how many and the first; the
    indices kept. Stamps that go back in time are left for :func:`check_timestamps` to refuse."""
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        return np.arange(len(t)), []
    repeated = np.flatnonzero(np.diff(t) == 0) + 1
    if not len(repeated):
        return np.arange(len(t)), []
    keep = np.setdiff1d(np.arange(len(t)), repeated)
    return keep, [{"check": "duplicated_stamps", "message": (
        f"{len(repeated)} sample(s) repeat the stamp before them, the first at sample {int(repeated[0])} ({float(t[repeated[0]])!r} s): "
        "each dropped, the first sample of a stamp kept")}]


def as_recorded_quaternions(q: Any, source: str) -> tuple[FloatArray, list[dict[str, str]]]:
    """A file's quaternions normalised where their norm is within :data:`RECORDED_NORM_TOLERANCE` of 1 (with a finding
    where any is further from it than a rounding, :data:`~imubench.core.rotations.UNIT_NORM_TOLERANCE`); beyond, the
    project error naming the first. Gaps (all four NaN) are left as they are."""
    from imubench.core.rotations import UNIT_NORM_TOLERANCE

    arr = np.asarray(q, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 4 or not len(arr):
        return arr, []
    gap = np.isnan(arr).all(axis=1)
    with np.errstate(over="ignore", invalid="ignore"):
        norm = np.linalg.norm(arr, axis=1)
    off = np.abs(norm - 1.0)
    bad = ~gap & ~(off <= RECORDED_NORM_TOLERANCE)
    if bad.any():
        k = int(np.argmax(bad))
        raise ImubenchError(f"expected a unit quaternion [w, x, y, z] (norm 1 +- {RECORDED_NORM_TOLERANCE:g} as a file holds it), got norm "
                            f"{norm[k]:.6g}", source=source, sample=k)
    loose = ~gap & (off > UNIT_NORM_TOLERANCE)
    out = np.where(gap[:, None], arr, arr / np.where(gap, 1.0, norm)[:, None])
    if not loose.any():
        return out, []
    worst = int(np.argmax(np.where(loose, off, -1.0)))
    return out, [{"check": "quaternion_norm", "message": (
        f"{int(loose.sum())} quaternion(s) have a norm off 1 by more than {UNIT_NORM_TOLERANCE:g}, the first at sample "
        f"{int(np.argmax(loose))}, the furthest {norm[worst]:.4g} at sample {worst}: normalised (their direction kept)")}]


def stamp_jitter(t_s: np.ndarray) -> tuple[float, float, float]:
    """How far stamps ``t_s`` stray from one rate's straight line (sample index against time): the line's interval, the
    largest and the RMS distance from it, seconds."""
    t = np.asarray(t_s, dtype=float)
    k = np.arange(len(t), dtype=float)
    slope, intercept = np.polyfit(k - k.mean(), t - t.mean(), 1)
    res = (t - t.mean()) - (intercept + slope * (k - k.mean()))
    return float(slope), float(np.abs(res).max()), float(np.sqrt(np.mean(res**2)))


def _check_vectors(values: Any, n: int, what: str, source: str, limit: float) -> FloatArray:
    arr = np.asarray(values, dtype=float)
    if arr.shape != (n, 3):
        raise ImubenchError(f"expected {what} of shape ({n}, 3), got {arr.shape}", source=source)
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ImubenchError(f"expected finite {what}, got {arr[bad][0]}", source=source, sample=_first(bad))
    bad = np.abs(arr) > limit
    if bad.any():
        raise ImubenchError(f"expected {what} within +-{limit:g}, got {arr[bad][0]:.6g}", source=source, sample=_first(bad))
    return arr


def _masks(masks: Mapping[str, Any], n: int, source: str) -> Mapping[str, NDArray[np.bool_]]:
    out = {}
    for name, mask in masks.items():
        arr = np.asarray(mask)
        if arr.shape != (n,) or arr.dtype != bool:
            raise ImubenchError(
                f"expected mask {name!r} to be a boolean vector of length {n}, got {arr.dtype} {arr.shape}",
                source=source,
            )
        out[str(name)] = _frozen(arr, bool)
    return MappingProxyType(out)


@dataclass(frozen=True)
class AttitudeSeries:
    """Orientation over time: ``q_wxyz[k] = q_parent_child`` at ``t_s[k]``.

    ``q_parent_child`` rotates child-frame coordinates into the parent frame, for example
    ``parent="vicon_world", child="lframe"`` for the Vicon attitude of the L-frame.

    Attributes:
        t_s: timestamps, seconds on ``clock``, strictly increasing, shape (T,).
        q_wxyz: unit quaternions, scalar first, shape (T, 4); stored sign-continuous.
        parent: name of frame a (the frame the child's coordinates are rotated into).
        child: name of frame b (the body or sensor frame).
        source: where the data came from (file path or description), used in errors.
        clock: name of the clock ``t_s`` is measured on.
        gap_t_s: timestamps of samples that were recorded but carry no attitude (an
            occluded Vicon frame, a dropped packet); resampling never interpolates across
            them. Sorted, shape (G,).
        masks: named boolean per-sample masks (e.g. BROAD's ``movement``).
        positions_m: where the child frame was at each sample, metres in the parent frame, shape
            (T, 3), NaN where unknown (a mocap body's markers or position); None when not recorded.
            The physics method checks the magnetic field's homogeneity against it.
        cov_rad2: an estimator's stated covariance of its attitude error, rad^2, shape (T, 3, 3): of the error
            ``d`` with ``q_true^-1 * q = exp(d)`` (``q = q_parent_child``), so in child-frame coordinates; None
            when the estimator states none. The score's NEES (:func:`imubench.measures.metrics.nees`) reads it. A float32
            or float64 array that is no view of another is kept, made read-only, not copied.
    """

    t_s: FloatArray
    q_wxyz: FloatArray
    parent: str
    child: str
    source: str = ""
    clock: str = ""
    gap_t_s: FloatArray = field(default_factory=lambda: np.empty(0))
    masks: Mapping[str, NDArray[np.bool_]] = field(default_factory=dict)
    positions_m: FloatArray | None = None
    cov_rad2: FloatArray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        t = check_timestamps(self.t_s, self.source, min_samples=1)
        q = np.asarray(self.q_wxyz, dtype=float)
        if q.shape != (len(t), 4):
            raise ImubenchError(f"expected quaternions of shape ({len(t)}, 4), got {q.shape}", source=self.source)
        q = continuous(normalized(q, source=self.source), in_place=True)  # normalized() made it: ours to change and keep
        gaps = np.sort(np.asarray(self.gap_t_s, dtype=float).ravel())
        if not np.isfinite(gaps).all():
            raise ImubenchError("expected finite gap timestamps", source=self.source)
        object.__setattr__(self, "t_s", t)
        q.setflags(write=False)
        object.__setattr__(self, "q_wxyz", q)
        object.__setattr__(self, "gap_t_s", _frozen(gaps))
        object.__setattr__(self, "masks", _masks(self.masks, len(t), self.source))
        if self.positions_m is not None:
            pos = np.asarray(self.positions_m, dtype=float)
            if pos.shape != (len(t), 3):
                raise ImubenchError(f"expected positions of shape ({len(t)}, 3), got {pos.shape}", source=self.source)
            if np.isinf(pos).any():
                raise ImubenchError("expected finite positions (NaN where unknown)", source=self.source, sample=int(np.argmax(np.isinf(pos).any(axis=1))))
            object.__setattr__(self, "positions_m", _frozen(pos))
        if self.cov_rad2 is not None:
            cov = np.asarray(self.cov_rad2)
            if cov.dtype not in (np.float32, np.float64):  # float32 is enough for a NEES, and half the memory
                cov = cov.astype(float)
            if cov.shape != (len(t), 3, 3):
                raise ImubenchError(f"expected attitude covariances of shape ({len(t)}, 3, 3), got {cov.shape}", source=self.source)
            if not np.isfinite(cov).all():
                raise ImubenchError("expected finite attitude covariances", source=self.source,
                                    sample=int(np.argmax(~np.isfinite(cov).all(axis=(1, 2)))))
            # a fresh array that owns its data (an estimator's output) is frozen where it is, not copied: an hour's is 50 MB
            owned = (cov is self.cov_rad2 and not isinstance(cov.base, np.ndarray)  # no view of another array
                     and cov.flags.c_contiguous and cov.flags.writeable)
            if owned:
                cov.setflags(write=False)
            object.__setattr__(self, "cov_rad2", cov if owned else _frozen(cov))

    def __len__(self) -> int:
        return len(self.t_s)

    def in_convention(self, convention: str, parent: str | None = None) -> AttitudeSeries:
        """This attitude (``q_earth_child`` of an earth frame its name gives the convention of: ``*_enu``, ``*_ned``,
        ``*_nwu``) with its earth frame in ``convention`` (the same up and north, other axes) and its parent renamed to
        say so (``wb3ekf_nwu`` -> ``wb3ekf_enu``), or named ``parent``. A stated covariance is of the child frame's
        error: it stays."""
        import dataclasses

        from imubench.core import earth
        from imubench.core.rotations import multiply

        parent = earth.renamed(self.parent, convention) if parent is None else parent
        q = multiply(earth.q_between(convention, earth.convention_of(self.parent)), self.q_wxyz)
        return dataclasses.replace(self, q_wxyz=q, parent=parent)

    def subset(self, keep: NDArray[np.bool_]) -> AttitudeSeries:
        """A new series with the samples where ``keep`` is true (masks follow, gaps kept)."""
        return AttitudeSeries(
            self.t_s[keep],
            self.q_wxyz[keep],
            self.parent,
            self.child,
            source=self.source,
            clock=self.clock,
            gap_t_s=self.gap_t_s,
            masks={k: v[keep] for k, v in self.masks.items()},
            positions_m=None if self.positions_m is None else self.positions_m[keep],
            cov_rad2=None if self.cov_rad2 is None else self.cov_rad2[keep],
        )


@dataclass(frozen=True)
class ImuSeries:
    """Raw inertial samples in one sensor frame.

    Attributes:
        t_s: timestamps, seconds on ``clock``, strictly increasing, shape (T,).
        gyr_rad_s: angular rate, rad/s, shape (T, 3).
        acc_m_s2: specific force, m/s^2 (about +9.81 on the up axis at rest), shape (T, 3).
        mag_uT: magnetic field, microtesla, shape (T, 3), or ``None`` without magnetometer.
        frame: name of the sensor frame the three axes belong to.
        source: where the data came from, used in errors.
        clock: name of the clock ``t_s`` is measured on.
        mag_units: ``"uT"``; or ``"arbitrary"`` (a magnetometer normalised or in raw counts): its direction is
            kept and it is scaled to a median norm of :data:`NOMINAL_FIELD_UT`, after which the series says
            ``"nominal"`` (its magnitude is no measurement: the norm checks do not apply). Left None, the
            units of the enclosing :func:`magnetometer_units` (microtesla outside one).

    Construction rejects values that are clearly in the wrong unit or damaged: an
    accelerometer whose median norm is below 3 m/s^2 (in g), a magnetometer whose median
    norm is below 2 (gauss) or above 2000 (nanotesla), and any axis beyond
    ``MAX_GYR_RAD_S``, ``MAX_ACC_M_S2`` or ``MAX_MAG_UT``.
    """

    t_s: FloatArray
    gyr_rad_s: FloatArray
    acc_m_s2: FloatArray
    mag_uT: FloatArray | None = None
    frame: str = "sensor"
    source: str = ""
    clock: str = ""
    mag_units: str | None = None

    def __post_init__(self) -> None:
        t = check_timestamps(self.t_s, self.source, min_samples=2)
        n = len(t)
        units = _MAG_UNITS.get() if self.mag_units is None else self.mag_units
        if units not in (*MAG_UNITS, "nominal"):
            raise ImubenchError(f"magnetometer units: expected one of {', '.join(MAG_UNITS)}, got {units!r}", source=self.source)
        gyr = _check_vectors(self.gyr_rad_s, n, "gyro rates in rad/s (deg/s given?)", self.source, MAX_GYR_RAD_S)
        acc = _check_vectors(self.acc_m_s2, n, "specific force in m/s^2", self.source, MAX_ACC_M_S2)
        acc_norm = float(np.median(np.linalg.norm(acc, axis=1)))
        if acc_norm < 3.0:
            raise ImubenchError(
                f"median accelerometer norm is {acc_norm:.4g}: expected m/s^2 (about {STANDARD_GRAVITY} at rest; g given?)",
                source=self.source,
            )
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "gyr_rad_s", _frozen(gyr))
        object.__setattr__(self, "acc_m_s2", _frozen(acc))
        if self.mag_uT is not None and units == "uT":
            mag = _check_vectors(self.mag_uT, n, "magnetic field in microtesla", self.source, MAX_MAG_UT)
            mag_norm = float(np.median(np.linalg.norm(mag, axis=1)))
            if not 2.0 <= mag_norm <= 2000.0:
                raise ImubenchError(
                    f"median magnetometer norm is {mag_norm:.4g}: expected microtesla (Earth's field is 25-65; "
                    "a magnetometer in other units, or normalised: declare its mag_units arbitrary, in the manifest or "
                    "to the reader)",
                    source=self.source, option="mag_units",
                )
            object.__setattr__(self, "mag_uT", _frozen(mag))
        elif self.mag_uT is not None:
            mag = _check_vectors(self.mag_uT, n, "magnetic field (arbitrary units)", self.source, np.inf)
            if units == "arbitrary":
                mag_norm = float(np.median(np.linalg.norm(mag, axis=1)))
                if not mag_norm > 0:
                    raise ImubenchError("the magnetometer's median norm is 0: no direction to use", source=self.source)
                mag = mag * (NOMINAL_FIELD_UT / mag_norm)
            object.__setattr__(self, "mag_uT", _frozen(mag))
            units = "nominal"
        object.__setattr__(self, "mag_units", "uT" if self.mag_uT is None else units)

    def __len__(self) -> int:
        return len(self.t_s)

    def window(self, start: int, stop: int) -> ImuSeries:
        """The samples ``start:stop`` as a new series (same frame, clock and source)."""
        return ImuSeries(self.t_s[start:stop], self.gyr_rad_s[start:stop], self.acc_m_s2[start:stop],
                         None if self.mag_uT is None else self.mag_uT[start:stop], frame=self.frame, source=self.source, clock=self.clock,
                         mag_units=self.mag_units)

    @property
    def has_mag(self) -> bool:
        return self.mag_uT is not None


#: Coordinates whose median tells metres from millimetres (:class:`MarkerSeries`).
UNITS_SAMPLE = 100_000


@dataclass(frozen=True)
class MarkerSeries:
    """Optical marker trajectories.

    Attributes:
        t_s: timestamps, seconds on ``clock``, strictly increasing, shape (T,).
        positions_m: marker positions in metres in ``frame``, shape (T, M, 3); all three
            coordinates NaN where a marker was not seen.
        names: marker names, M unique strings.
        frame: name of the motion-capture world frame.
        source: where the data came from, used in errors.
        clock: name of the clock ``t_s`` is measured on.

    Construction rejects coordinates whose median magnitude exceeds 100 (millimetres given
    as metres; the median of :data:`UNITS_SAMPLE` coordinates spread evenly over the recording)
    and markers with only some coordinates missing.
    """

    t_s: FloatArray
    positions_m: FloatArray
    names: tuple[str, ...]
    frame: str = "mocap_world"
    source: str = ""
    clock: str = ""

    def __post_init__(self) -> None:
        t = check_timestamps(self.t_s, self.source, min_samples=1)
        names = tuple(str(n) for n in self.names)
        pos = np.asarray(self.positions_m, dtype=float)
        if pos.shape != (len(t), len(names), 3):
            raise ImubenchError(
                f"expected marker positions of shape ({len(t)}, {len(names)}, 3), got {pos.shape}", source=self.source
            )
        if len(set(names)) != len(names) or not all(names):
            raise ImubenchError(f"expected unique, non-empty marker names, got {list(names)}", source=self.source)
        if np.isinf(pos).any():
            raise ImubenchError("expected finite marker positions (NaN marks a gap)", source=self.source, sample=_first(np.isinf(pos)))
        nan = np.isnan(pos)
        partial = nan.any(axis=2) & ~nan.all(axis=2)
        if partial.any():
            k, m = np.argwhere(partial)[0]
            raise ImubenchError(
                f"marker {names[m]!r} has only some coordinates missing: expected x, y, z all present or all missing",
                source=self.source,
                sample=int(k),
            )
        flat = pos.reshape(-1)
        seen = flat[:: max(1, flat.size // UNITS_SAMPLE)]  # evenly spread coordinates decide the units as well as all of them
        seen = np.abs(seen[~np.isnan(seen)])
        if seen.size and float(np.median(seen)) > 100.0:
            raise ImubenchError(
                f"median marker coordinate is {np.median(seen):.4g}: expected metres (millimetres given?)",
                source=self.source,
            )
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "positions_m", _frozen(pos))
        object.__setattr__(self, "names", names)

    def __len__(self) -> int:
        return len(self.t_s)

    @property
    def visible(self) -> NDArray[np.bool_]:
        """Boolean (T, M): where each marker was seen."""
        return ~np.isnan(self.positions_m[..., 0])

    def index(self, name: str) -> int:
        """Column of marker ``name``; a clear error lists the names there are."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ImubenchError(f"no marker {name!r}: the markers are {list(self.names)}", source=self.source) from None


Series = Union[AttitudeSeries, ImuSeries, MarkerSeries]


@dataclass(frozen=True)
class Recording:
    """Several streams, each on its own clock, and metadata (attribution, device, rate...).

    Attributes:
        streams: stream name -> series.
        metadata: free-form string-keyed metadata (JSON-serialisable values).
        source: the file or folder the recording was read from.
    """

    streams: Mapping[str, Series]
    metadata: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        if not self.streams:
            raise ImubenchError("expected at least one stream", source=self.source)
        for name, stream in self.streams.items():
            if not isinstance(stream, (AttitudeSeries, ImuSeries, MarkerSeries)):
                raise ImubenchError(f"stream {name!r} is a {type(stream).__name__}, not a series", source=self.source)
        object.__setattr__(self, "streams", MappingProxyType(dict(self.streams)))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    def of_type(self, kind: type) -> dict[str, Series]:
        """The streams that are instances of ``kind``, by name."""
        return {k: v for k, v in self.streams.items() if isinstance(v, kind)}

    def pick(self, kind: type, name: str | None = None) -> Series:
        """The stream called ``name``, or the only stream of ``kind``; a clear error otherwise."""
        if name is not None:
            if name not in self.streams:
                raise ImubenchError(f"no stream {name!r}: the streams are {list(self.streams)}", source=self.source)
            stream = self.streams[name]
            if not isinstance(stream, kind):
                raise ImubenchError(
                    f"stream {name!r} is a {type(stream).__name__}, expected a {kind.__name__}", source=self.source
                )
            return stream
        found = self.of_type(kind)
        if len(found) != 1:
            have = {k: type(v).__name__ for k, v in self.streams.items()}
            raise ImubenchError(
                f"expected exactly one {kind.__name__} stream, the streams are {have}: name one as FILE#STREAM",
                source=self.source,
            )
        return next(iter(found.values()))
