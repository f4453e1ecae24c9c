"""Device models of the virtual lab: clocks, mounting, the Vicon, the WB-3 and the InertiaCube3.

Each model turns the 1 kHz truth of :mod:`imubench.sim.playback` into what the device
records, with the parameters of ``sim_models/defaults.toml`` (where each one's source is
given) and a random generator of its own. The Vicon clock is the reference: true time is
Vicon time. A device clock stamps a sample taken at true time ``t`` with
``offset_s + (1 + drift_ppm 1e-6) t + jitter``; :meth:`Clock.to_reference` inverts that
into the scoring model's ``t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numba import njit
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries
from imubench.estimators.ic3 import EulerKfParams, euler_kf
from imubench.sim.playback import Truth

FloatArray = NDArray[np.float64]
RANDOM = "random"


@dataclass(frozen=True)
class Clock:
    """A device clock: ``t_dev = offset_s + (1 + drift_ppm 1e-6) t_true + N(0, jitter_s^2)``."""

    offset_s: float
    drift_ppm: float
    jitter_s: float

    @property
    def rate(self) -> float:
        return 1.0 + self.drift_ppm * 1e-6

    def stamp(self, t_true_s: FloatArray, rng: np.random.Generator, what: str) -> FloatArray:
        """Device timestamps of samples taken at ``t_true_s``; they must stay increasing."""
        t = self.offset_s + self.rate * np.asarray(t_true_s, dtype=float)
        if self.jitter_s > 0:
            t = t + rng.normal(0.0, self.jitter_s, len(t))
        if len(t) > 1 and not (np.diff(t) > 0).all():
            raise ImubenchError(f"{what}: a clock jitter of {self.jitter_s} s reorders the samples: lower jitter_s")
        return t

    def true_time(self, t_dev_s: FloatArray) -> FloatArray:
        """True time of the (jitter-free) device times ``t_dev_s``."""
        return (np.asarray(t_dev_s, dtype=float) - self.offset_s) / self.rate

    def sample_times(self, rate_hz: float, duration_s: float) -> tuple[FloatArray, FloatArray]:
        """The ticks ``k / rate_hz`` of this clock within true time [0, ``duration_s``], and their true times."""
        k0 = math.ceil(self.offset_s * rate_hz)
        k1 = math.floor((self.offset_s + self.rate * duration_s) * rate_hz)
        t_dev = np.arange(k0, k1 + 1) / rate_hz
        return t_dev, self.true_time(t_dev)

    def to_reference(self) -> tuple[float, float]:
        """``(offset_s, drift_ppm)`` of ``t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev``."""
        return -self.offset_s / self.rate, (1.0 / self.rate - 1.0) * 1e6


def draw_clock(spec: Mapping[str, Any], limits: Mapping[str, Any], rng: np.random.Generator) -> Clock:
    """The clock of ``spec`` (``offset_s``, ``drift_ppm``: numbers or "random"; ``jitter_s``)."""
    offset = rng.uniform(-limits["offset_max_s"], limits["offset_max_s"])  # always drawn: one stream per choice
    drift = rng.uniform(-limits["drift_max_ppm"], limits["drift_max_ppm"])
    return Clock(
        float(offset if spec["offset_s"] == RANDOM else spec["offset_s"]),
        float(drift if spec["drift_ppm"] == RANDOM else spec["drift_ppm"]),
        float(spec["jitter_s"]),
    )


def draw_mounting(spec: Any, rng: np.random.Generator, where: str) -> FloatArray:
    """``q_body`` (L-frame -> device frame): uniform on SO(3) for "random", else the given [w, x, y, z]."""
    q = rot.random(1, rng)[0]
    if spec == RANDOM:
        return q if q[0] >= 0 else -q
    v = np.asarray(spec, dtype=float)
    if v.shape != (4,) or abs(np.linalg.norm(v) - 1.0) > 1e-6:
        raise ImubenchError(f"{where}.mounting: expected \"random\" or a unit quaternion [w, x, y, z], got {spec!r}")
    return v / np.linalg.norm(v)


class GridSampler:
    """Values on the regular truth grid, linearly interpolated at the times ``t_s``, fed one stretch
    of the grid at a time (:meth:`feed`): what a device takes from the 1 kHz truth without holding it.

    Exact on grid points. Between them, on trial A at 1 kHz the error is at most 0.012 deg/s
    (gyro), 3e-4 m/s^2 and 5e-4 uT against a cubic spline: a twentieth of the WB-3's LSB.

    Args:
        t_first_s, t_last_s, n_grid: the grid, ``n_grid`` evenly spaced times from ``t_first_s`` to ``t_last_s``.
        t_s: where to sample, seconds, increasing.
        shape: the shape of one sample's values.
    """

    def __init__(self, t_first_s: float, t_last_s: float, n_grid: int, t_s: FloatArray, shape: tuple[int, ...]) -> None:
        rate = (n_grid - 1) / (t_last_s - t_first_s)
        k = (np.asarray(t_s, dtype=float) - t_first_s) * rate
        if k.size and (k.min() < -1e-9 or k.max() > n_grid - 1 + 1e-9):
            raise ImubenchError(f"cannot sample the truth at {k.min() / rate:.6f}-{k.max() / rate:.6f} s: it covers {t_first_s}-{t_last_s} s")
        if k.size > 1 and not (np.diff(k) >= 0).all():
            raise ImubenchError("the truth is sampled at increasing times only")
        self.i = np.clip(np.floor(k), 0, n_grid - 2).astype(np.int32 if n_grid < 2**31 else np.int64)
        self.w = k - self.i
        self.out = np.empty((len(k), *shape))
        self._filled = 0

    def like(self, shape: tuple[int, ...]) -> GridSampler:
        """Another sampler at the same times (sharing their grid positions) for values of ``shape``."""
        other = object.__new__(GridSampler)
        other.i, other.w, other.out, other._filled = self.i, self.w, np.empty((len(self.i), *shape)), 0
        return other

    def feed(self, i0: int, values: FloatArray) -> None:
        """Grid samples ``i0 .. i0 + len(values) - 1``; consecutive stretches overlap by one sample."""
        r0, r1 = np.searchsorted(self.i, [i0, i0 + len(values) - 1])
        if r0 != self._filled:
            raise ImubenchError(f"the truth was fed out of order: grid sample {i0}, after {self._filled} of {len(self.i)} samples")
        width = self.out[0].size if len(self.out) else 0
        _interpolate(values.reshape(len(values), width), self.i[r0:r1] - i0, self.w[r0:r1], self.out[r0:r1].reshape(r1 - r0, width))
        self._filled = r1

    def result(self) -> FloatArray:
        """The sampled values (all of them: the grid must have been fed to its end)."""
        if self._filled != len(self.out):
            raise ImubenchError(f"the truth ended before {len(self.out) - self._filled} of {len(self.out)} samples")
        return self.out


def sample(t_grid_s: FloatArray, values: FloatArray, t_s: FloatArray) -> FloatArray:
    """``values`` (T, ...) on the regular truth grid ``t_grid_s`` at the times ``t_s`` (increasing), linearly
    interpolated: a :class:`GridSampler` fed the whole grid."""
    sampler = GridSampler(t_grid_s[0], t_grid_s[-1], len(t_grid_s), t_s, values.shape[1:])
    sampler.feed(0, values)
    return sampler.result()


class Lowpass:
    """Cascaded first-order low-passes of a signal sampled at ``fs_hz``, started in steady state and fed
    one stretch at a time (consecutive stretches overlap by one sample), which gives exactly the
    filtering of the whole signal at once.

    Each stage is the bilinear transform of ``w / (s + w)``:
    ``y[n] = a y[n-1] + b (x[n] + x[n-1])`` with ``b = wT / (2 + wT)``, ``a = (2 - wT) / (2 + wT)``,
    solved as the lower-bidiagonal system it is (:func:`_bidiagonal_solve`, which gives LAPACK's
    ``solve_banded``). A stretch's first row is the overlapping sample, whose output is
    known, so the recursion carries on from it exactly.
    """

    def __init__(self, fs_hz: float, cutoffs_hz: list[float]) -> None:
        self.stages = []
        for fc in cutoffs_hz:
            wt = 2 * np.pi * fc / fs_hz
            self.stages.append(((2 - wt) / (2 + wt), wt / (2 + wt)))
        self._last: list[FloatArray] | None = None

    def __call__(self, values: FloatArray) -> FloatArray:
        """The filtered stretch ``values`` (T, C)."""
        y = np.asarray(values, dtype=float)
        n = len(y)
        last = []
        for s, (a, b) in enumerate(self.stages):
            rhs = np.empty_like(y)
            # before the first sample, steady state: y[-1] = x[-1] = x[0], and the DC gain is 1
            rhs[0] = y[0] if self._last is None else self._last[s]
            rhs[1:] = b * (y[1:] + y[:-1])
            y = np.empty_like(rhs)
            _bidiagonal_solve(rhs.reshape(n, -1), a, y.reshape(n, -1))
            last.append(y[-1].copy())
        self._last = last
        return y


def first_order_lowpass(values: FloatArray, fs_hz: float, cutoffs_hz: list[float]) -> FloatArray:
    """Cascaded first-order low-passes of the whole of ``values`` (T, C) sampled at ``fs_hz``: one :class:`Lowpass`."""
    return Lowpass(fs_hz, cutoffs_hz)(values)


def _in_device_frame(q_body: FloatArray, v_site: FloatArray) -> FloatArray:
    """Site-frame vectors (T, 3) in the device frame (``q_body`` rotates L-frame coordinates into it),
    row by row in a fixed order, so a stretch gives the bits of the whole."""
    out = np.empty((len(v_site), 3))
    _rotate_rows(rot.to_matrix(q_body), np.ascontiguousarray(v_site, dtype=float), out)
    return out


@njit(cache=True)
def _rotate_rows(r, v, out):  # pragma: no cover - compiled (tests hold it equal to numpy and LAPACK)
    """``out[k] = r v[k]`` as ``v0 r[:, 0] + v1 r[:, 1] + v2 r[:, 2]``, in that order."""
    for k in range(v.shape[0]):
        for i in range(3):
            out[k, i] = v[k, 0] * r[i, 0] + v[k, 1] * r[i, 1] + v[k, 2] * r[i, 2]


@njit(cache=True)
def _interpolate(values, i, w, out):  # pragma: no cover - compiled (tests hold it equal to numpy and LAPACK)
    """``out[r] = values[i[r]] (1 - w[r]) + values[i[r] + 1] w[r]``, rows of flattened samples."""
    for r in range(i.shape[0]):
        j, wr = i[r], w[r]
        for c in range(values.shape[1]):
            out[r, c] = values[j, c] * (1.0 - wr) + values[j + 1, c] * wr


@njit(cache=True, fastmath={"contract"})
def _bidiagonal_solve(rhs, a, out):  # pragma: no cover - compiled (tests hold it equal to numpy and LAPACK)
    """``out[0] = rhs[0]``, ``out[k] = rhs[k] + a out[k-1]``: the unit lower-bidiagonal system with ``-a`` below
    the diagonal. Multiply and add may be fused, as LAPACK's substitution fuses them where the CPU can, so
    the result is ``scipy.linalg.solve_banded``'s (to the bit on this project's machines; a test holds them
    equal to rounding)."""
    for c in range(rhs.shape[1]):
        out[0, c] = rhs[0, c]
    for k in range(1, rhs.shape[0]):
        for c in range(rhs.shape[1]):
            out[k, c] = rhs[k, c] + a * out[k - 1, c]


def _quantise(x: FloatArray, full_scale: FloatArray, bits: int) -> FloatArray:
    """Saturate at +-full scale and round to the ADC's LSB (2 full_scale / 2^bits), in place."""
    lsb = 2.0 * full_scale / 2**bits
    np.divide(x, lsb, out=x)
    np.rint(x, out=x)
    np.clip(x, -(2 ** (bits - 1)), 2 ** (bits - 1) - 1, out=x)
    x *= lsb
    return x


def _scale_matrix(rng: np.random.Generator, gain_std: float, misalignment_rad: float, *, defines_frame: bool = False) -> FloatArray:
    """Gain errors on the diagonal, small-angle axis misalignment off it.

    ``defines_frame``: the sensor whose axes define the device frame (the gyro: the frame a
    rate-based alignment measures, as BROAD's and qmt's do) is misaligned symmetrically, so that
    the orthonormal frame nearest its axes (the rotation of the matrix's polar decomposition) is
    the device frame; its axes are still not orthogonal. The others also turn from that frame.
    """
    e = rng.normal(0.0, misalignment_rad, (3, 3)) * (1 - np.eye(3))
    if defines_frame:
        e = np.triu(e) + np.triu(e).T
    return np.diag(1.0 + rng.normal(0.0, gain_std, 3)) @ (np.eye(3) + e)


@dataclass(frozen=True)
class Grid:
    """The truth's time grid: ``n`` samples ``k / rate_hz`` (seconds), played a stretch at a time."""

    rate_hz: float
    n: int

    @property
    def t_last_s(self) -> float:
        return (self.n - 1) / self.rate_hz

    def sampler(self, t_s: FloatArray, shape: tuple[int, ...]) -> GridSampler:
        return GridSampler(0.0, self.t_last_s, self.n, t_s, shape)


class Recorder(Protocol):
    """A device recording the truth: :meth:`feed` it the truth a stretch at a time (stretches
    overlap by one sample), then :meth:`finish` gives the recording and what it hides."""

    def feed(self, i0: int, truth: Truth) -> None: ...

    def finish(self) -> tuple[Any, dict[str, Any]]: ...


class Vicon:
    """Marker positions at the Vicon rate with white noise and occlusions (NaN gaps)."""

    def __init__(self, grid: Grid, markers: list[str], cfg: Mapping[str, Any], duration_s: float, rng: np.random.Generator) -> None:
        rate = cfg["rate_hz"]
        n = int(math.floor(duration_s * rate + 1e-9)) + 1
        self.t = np.arange(n) / rate
        self.names, self.cfg, self.duration_s, self.rng = list(markers), cfg, duration_s, rng
        self.sampler = grid.sampler(self.t, (len(self.names), 3))

    def feed(self, i0: int, truth: Truth) -> None:
        self.sampler.feed(i0, np.stack([truth.markers_m[m] for m in self.names], axis=1))

    def finish(self) -> tuple[MarkerSeries, dict[str, Any]]:
        """The markers, and what was done to them: ``filled_spans_s`` (spline-filled, every marker) and
        ``swapped_spans_s`` (V1 and V2 labelled the other's), Vicon time."""
        cfg, rng, t, duration_s = self.cfg, self.rng, self.t, self.duration_s
        pos = self.sampler.result() @ tilt_matrix(cfg["tilt_deg"])  # physical -> Vicon world: R_tilt^T p, row-wise
        pos += rng.normal(0.0, cfg["noise_m"], pos.shape)
        if cfg["occlusion_rate_hz"] > 0:
            for j in range(len(self.names)):
                for _ in range(rng.poisson(cfg["occlusion_rate_hz"] * duration_s)):
                    start = rng.uniform(0.0, duration_s)
                    length = rng.exponential(cfg["occlusion_mean_s"])
                    pos[np.searchsorted(t, start) : np.searchsorted(t, start + length), j] = np.nan
        info: dict[str, Any] = {}
        if cfg["fill_count"] > 0:
            info["filled_spans_s"] = [spline_fill(t, pos, a, cfg["fill_s"]) for a in _span_starts(rng, int(cfg["fill_count"]), cfg["fill_s"], duration_s)]
        if cfg["swap_count"] > 0:
            i, j = self.names.index("V1"), self.names.index("V2")
            info["swapped_spans_s"] = []
            for a in _span_starts(rng, int(cfg["swap_count"]), cfg["swap_s"], duration_s):
                k = slice(np.searchsorted(t, a), np.searchsorted(t, a + cfg["swap_s"]))
                pos[k, [i, j]] = pos[k, [j, i]]
                info["swapped_spans_s"].append([float(t[k][0]), float(t[k][-1])])
        return MarkerSeries(t, pos, self.names, frame="vicon_world", source="imubench simulate: vicon", clock="vicon"), info


def q_tilt(tilt_deg: Any) -> FloatArray:
    """``q_physical_vicon`` of a Vicon world turned off level by ``tilt_deg`` (degrees about its x, then its y axis):
    Vicon coordinates into the physical (level) world's. The identity for ``[0, 0]``."""
    tx, ty = np.radians(np.asarray(tilt_deg, dtype=float))
    return rot.multiply(rot.from_rotvec([tx, 0.0, 0.0]), rot.from_rotvec([0.0, ty, 0.0]))


def tilt_matrix(tilt_deg: Any) -> FloatArray:
    """The matrix of :func:`q_tilt`."""
    return rot.to_matrix(q_tilt(tilt_deg))


def _span_starts(rng: np.random.Generator, count: int, length_s: float, duration_s: float) -> list[float]:
    """``count`` start times of spans ``length_s`` long, in the middle 80 % of the trial, none overlapping
    (evenly spread slots, a uniform draw inside each)."""
    lo, hi = 0.1 * duration_s, 0.9 * duration_s
    slot = (hi - lo) / count
    if slot < 2 * length_s:
        raise ImubenchError(f"vicon: {count} spans of {length_s:g} s do not fit apart in a {duration_s:g} s trial")
    return sorted(float(lo + k * slot + rng.uniform(0.0, slot - length_s)) for k in range(count))


def spline_fill(t: FloatArray, pos: FloatArray, start_s: float, length_s: float, context: int = 10) -> list[float]:
    """Replace every marker's positions (``pos``, (T, M, 3), in place) from ``start_s`` for ``length_s`` by a
    cubic spline through the ``context`` frames on each side, as a mocap system fills a gap where the
    markers were lost. Returns the filled span [first, last] frame time, seconds."""
    from scipy.interpolate import CubicSpline

    a, b = int(np.searchsorted(t, start_s)), int(np.searchsorted(t, start_s + length_s))
    known = np.r_[max(a - context, 0):a, b:min(b + context, len(t))]
    pos[a:b] = CubicSpline(t[known], pos[known], axis=0)(t[a:b])
    return [float(t[a]), float(t[b - 1])]


@dataclass(frozen=True)
class DeviceTruth:
    """What the device's recording hides: its mounting, earth frame and clock."""

    q_body: FloatArray
    q_world: FloatArray
    earth: str
    clock: Clock
    info: Mapping[str, float]


class Wb3:
    """Raw WB-3 gyro, accelerometer and magnetometer at its sample rate, in the WB-3 frame, and its gyro bias.

    The chain per sensor: the true signal in the device frame, the sensors' first-order
    bandwidths (and the gyros' 40 Hz RC filter), gain and axis-misalignment errors, bias
    (the gyro's with a random walk), white noise, then saturation and 12-bit quantisation.
    Samples are taken at ``k / rate_hz`` of the device clock; their stamps are those times.
    :meth:`finish` returns the series and the true gyro bias (rad/s, WB-3 frame) at the first and last sample.
    """

    def __init__(self, grid: Grid, cfg: Mapping[str, Any], duration_s: float, q_body: FloatArray, clock: Clock,
                 rng: np.random.Generator) -> None:
        self.cfg, self.q_body, self.clock, self.rng = cfg, q_body, clock, rng
        self.t_dev, self.t_true = clock.sample_times(cfg["rate_hz"], duration_s)
        self.filters = [Lowpass(grid.rate_hz, [cfg["gyro_bandwidth_hz"][j], cfg["gyro_rc_hz"]]) for j in range(3)]
        self.filters += [Lowpass(grid.rate_hz, [cfg["acc_bandwidth_hz"]]), Lowpass(grid.rate_hz, [cfg["mag_bandwidth_hz"]])]
        gyr = grid.sampler(self.t_true, (3,))
        self.samplers = {"gyr": gyr, "acc": gyr.like((3,)), "mag": gyr.like((3,))}  # one each: each is freed when used

    def feed(self, i0: int, truth: Truth) -> None:
        site = truth.sites["wb3"]
        gyr = _in_device_frame(self.q_body, site.gyr_rad_s)
        self.samplers["gyr"].feed(i0, np.hstack([self.filters[j](gyr[:, j : j + 1]) for j in range(3)]))
        self.samplers["acc"].feed(i0, self.filters[3](_in_device_frame(self.q_body, site.acc_m_s2)))
        mag = _in_device_frame(self.q_body, site.mag_uT)
        iron = np.asarray(self.cfg["iron_uT"], dtype=float)
        if iron.any():  # a magnet attached to the board from iron_from_s on: a field fixed in the device frame
            mag = mag + np.outer(truth.t_s >= self.cfg["iron_from_s"], iron)
        self.samplers["mag"].feed(i0, self.filters[4](mag))

    def finish(self) -> tuple[ImuSeries, dict[str, list[float]]]:
        cfg, rng, clock = self.cfg, self.rng, self.clock
        rate = cfg["rate_hz"]
        n = len(self.t_dev)
        bits = int(cfg["bits"])
        misalign = math.radians(cfg["misalignment_deg"])
        gyr_fs = np.radians(np.asarray(cfg["gyro_range_deg_s"], dtype=float))
        walk = math.radians(cfg["gyro_bias_walk_deg_s_sqrt_s"]) * math.sqrt(1.0 / rate)
        gyr_bias = rng.normal(0.0, math.radians(cfg["gyro_bias_deg_s"]), 3)
        walked = rng.normal(0.0, walk, (n, 3))
        np.cumsum(walked, axis=0, out=walked)
        walked += gyr_bias  # the bias at each sample: the initial one plus its random walk
        gyr_bias = walked
        del walked
        bias_ends = {"gyro_bias_start_rad_s": gyr_bias[0].tolist(), "gyro_bias_end_rad_s": gyr_bias[-1].tolist()}
        out = []
        for name, full_scale, noise_lsb, bias, gain in (
            ("gyr", gyr_fs, cfg["gyro_noise_lsb"], gyr_bias, cfg["gyro_gain_error"]),
            ("acc", np.full(3, cfg["acc_range_m_s2"]), cfg["acc_noise_lsb"], rng.normal(0.0, cfg["acc_bias_m_s2"], 3), cfg["acc_gain_error"]),
            ("mag", np.full(3, cfg["mag_range_uT"]), cfg["mag_noise_lsb"], rng.normal(0.0, cfg["mag_bias_uT"], 3), cfg["mag_gain_error"]),
        ):
            lsb = 2.0 * full_scale / 2**bits
            x = self.samplers.pop(name).result()
            measured = x @ _scale_matrix(rng, gain, misalign, defines_frame=name == "gyr").T  # in place from here: a long recording's arrays exist once
            del x
            measured += bias
            noise = rng.normal(0.0, 1.0, (n, 3))
            noise *= noise_lsb
            noise *= lsb
            measured += noise
            del noise
            out.append(_quantise(measured, full_scale, bits))
        stamps = clock.stamp(self.t_true, rng, "wb3") if clock.jitter_s > 0 else self.t_dev
        series = ImuSeries(stamps, out[0], out[1], out[2], frame="wb3_sensor", source="imubench simulate: wb3", clock="wb3")
        return series, bias_ends


def poll_times(cfg: Mapping[str, Any], duration_s: float, clock_rate: float, rng: np.random.Generator) -> FloatArray:
    """True times of the host's reads of the InertiaCube3 (the intervals of Fig. 6, before stamp jitter).

    The host polls every ``poll_period_s`` of its own clock (``clock_rate`` = 1 + drift); a
    poll is late by 1-2 periods with ``late_probability`` and stalled by 3-5 with
    ``stall_probability``.
    """
    period = cfg["poll_period_s"]
    n_polls = int(duration_s / period) + 2
    u = rng.uniform(size=n_polls)
    late = rng.integers(cfg["late_polls"][0], cfg["late_polls"][1] + 1, n_polls)
    stall = rng.integers(cfg["stall_polls"][0], cfg["stall_polls"][1] + 1, n_polls)
    p_late, p_stall = cfg["late_probability"], cfg["stall_probability"]
    if not (0 <= p_late and 0 <= p_stall and p_late + p_stall < 1):
        raise ImubenchError(f"ic3: late_probability + stall_probability must be in [0, 1), got {p_late} + {p_stall}")
    polls = np.where(u < p_stall, stall, np.where(u < p_stall + p_late, late, 1))
    t_read = (rng.uniform(0.0, period) + np.cumsum(polls) * period) / clock_rate
    return t_read[t_read <= duration_s]


class Ic3:
    """InertiaCube3 output as the host logs it: Euler angles of its own filter, read at irregular polls.

    Internally it samples its sensors at ``internal_rate_hz`` and runs
    :func:`imubench.estimators.ic3.euler_kf`. The host polls every ``poll_period_s`` of its
    clock, late by 1-2 periods with ``late_probability`` and stalled by 3-5 with
    ``stall_probability``; each read returns the newest internal sample at least
    ``latency_s`` old and is stamped by the host clock (offset, drift, jitter). :meth:`finish`
    returns the series and the mean and std of the data's age at its stamp (seconds).
    """

    def __init__(self, grid: Grid, cfg: Mapping[str, Any], duration_s: float, q_body: FloatArray, clock: Clock,
                 rng: np.random.Generator) -> None:
        self.cfg, self.duration_s, self.q_body, self.clock, self.rng = cfg, duration_s, q_body, clock, rng
        self.dt = 1.0 / cfg["internal_rate_hz"]
        tau = rng.uniform(0.0, self.dt) + np.arange(0.0, duration_s, self.dt)
        self.tau = tau[tau <= duration_s]
        self.sampler = grid.sampler(self.tau, (9,))

    def feed(self, i0: int, truth: Truth) -> None:
        site = truth.sites["ic3"]
        self.sampler.feed(i0, np.hstack([_in_device_frame(self.q_body, v) for v in (site.gyr_rad_s, site.acc_m_s2, site.mag_uT)]))

    def finish(self) -> tuple[AttitudeSeries, dict[str, float]]:
        cfg, rng, clock, tau, duration_s = self.cfg, self.rng, self.clock, self.tau, self.duration_s
        n = len(tau)
        gyr, acc, mag = np.split(self.sampler.result(), 3, axis=1)
        gyr_fs = math.radians(cfg["gyro_range_deg_s"])
        gyr = np.clip(gyr + rng.normal(0.0, math.radians(cfg["gyro_bias_deg_s"]), 3) + rng.normal(0.0, math.radians(cfg["gyro_noise_deg_s"]), (n, 3)), -gyr_fs, gyr_fs)
        acc = acc + rng.normal(0.0, cfg["acc_bias_m_s2"], 3) + rng.normal(0.0, cfg["acc_noise_m_s2"], (n, 3))
        mag = mag + rng.normal(0.0, cfg["mag_bias_uT"], 3) + rng.normal(0.0, cfg["mag_noise_uT"], (n, 3))
        params = EulerKfParams(
            rate_noise_rad_sqrt_s=math.radians(cfg["filter_rate_noise_deg_s"]),
            tilt_noise_rad=math.radians(cfg["filter_tilt_noise_deg"]),
            heading_noise_rad=math.radians(cfg["filter_heading_noise_deg"]),
            min_cos_pitch=cfg["min_cos_pitch"],
        )
        ypr = euler_kf(self.dt, gyr, acc, mag, params)

        t_read = poll_times(cfg, duration_s, clock.rate, rng)
        j = np.searchsorted(tau, t_read - cfg["latency_s"], side="right") - 1
        t_read, j = t_read[j >= 0], j[j >= 0]
        stamps = clock.stamp(t_read, rng, "ic3")
        q = rot.from_euler_zyx(ypr[j])
        series = AttitudeSeries(stamps, q, parent="ic3_earth_ned", child="ic3_sensor", source="imubench simulate: ic3", clock="ic3_host")
        age = t_read - tau[j]
        return series, {"data_age_mean_s": float(age.mean()), "data_age_std_s": float(age.std())}


def ideal_device(
    truth: Truth,
    t_true_s: FloatArray,
    q_world: FloatArray,
    q_body: FloatArray,
    clock: Clock,
    noise_rad: float,
    rng: np.random.Generator,
) -> AttitudeSeries:
    """A device that reports the true L-frame attitude (``q_ref = q_world q_dev q_body``) at ``t_true_s``,
    stamped by ``clock``, with white rotation noise of RMS angle ``noise_rad``: what an aligner must
    recover exactly, with no estimator error in the way."""
    q_lframe = sample(truth.t_s, truth.q_world_lframe, t_true_s)
    q_dev = rot.multiply(rot.multiply(rot.conjugate(q_world), q_lframe), rot.conjugate(q_body))
    q_dev = rot.multiply(q_dev, rot.from_rotvec(rng.normal(0.0, noise_rad / math.sqrt(3.0), (len(t_true_s), 3))))
    return AttitudeSeries(clock.stamp(t_true_s, rng, "ideal device"), q_dev, parent="earth", child="device", source="ideal device", clock="device")
