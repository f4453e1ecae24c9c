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
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_banded
from scipy.spatial.transform import Rotation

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
    q = rot.from_rotation(Rotation.random(random_state=rng))
    if spec == RANDOM:
        return q if q[0] >= 0 else -q
    v = np.asarray(spec, dtype=float)
    if v.shape != (4,) or abs(np.linalg.norm(v) - 1.0) > 1e-6:
        raise ImubenchError(f"{where}.mounting: expected \"random\" or a unit quaternion [w, x, y, z], got {spec!r}")
    return v / np.linalg.norm(v)


def sample(t_grid_s: FloatArray, values: FloatArray, t_s: FloatArray) -> FloatArray:
    """``values`` (T, ...) on the regular truth grid ``t_grid_s`` at the times ``t_s``, linearly interpolated.

    Exact on grid points. Between them, on trial A at 1 kHz the error is at most 0.012 deg/s
    (gyro), 3e-4 m/s^2 and 5e-4 uT against a cubic spline: a twentieth of the WB-3's LSB.
    """
    rate = (len(t_grid_s) - 1) / (t_grid_s[-1] - t_grid_s[0])
    k = (np.asarray(t_s, dtype=float) - t_grid_s[0]) * rate
    if k.size and (k.min() < -1e-9 or k.max() > len(t_grid_s) - 1 + 1e-9):
        raise ImubenchError(f"cannot sample the truth at {k.min() / rate:.6f}-{k.max() / rate:.6f} s: it covers {t_grid_s[0]}-{t_grid_s[-1]} s")
    i = np.clip(np.floor(k).astype(int), 0, len(t_grid_s) - 2)
    w = (k - i).reshape(-1, *([1] * (values.ndim - 1)))
    return values[i] * (1.0 - w) + values[i + 1] * w


def first_order_lowpass(values: FloatArray, fs_hz: float, cutoffs_hz: list[float]) -> FloatArray:
    """Cascaded first-order low-passes of ``values`` (T, C) sampled at ``fs_hz``, started in steady state.

    Each stage is the bilinear transform of ``w / (s + w)``:
    ``y[n] = a y[n-1] + b (x[n] + x[n-1])`` with ``b = wT / (2 + wT)``, ``a = (2 - wT) / (2 + wT)``,
    solved as the lower-bidiagonal system it is (LAPACK through ``scipy.linalg.solve_banded``,
    which spares importing ``scipy.signal``, 0.4 s, on every simulation).
    """
    y = np.asarray(values, dtype=float)
    n = len(y)
    for fc in cutoffs_hz:
        wt = 2 * np.pi * fc / fs_hz
        a, b = (2 - wt) / (2 + wt), wt / (2 + wt)
        rhs = np.empty_like(y)
        rhs[0] = y[0]  # steady state before the first sample: y[-1] = x[-1] = x[0], and the DC gain is 1
        rhs[1:] = b * (y[1:] + y[:-1])
        bands = np.vstack([np.ones(n), np.full(n, -a)])
        y = solve_banded((1, 0), bands, rhs, check_finite=False)
    return y


def _in_device_frame(q_body: FloatArray, v_site: FloatArray) -> FloatArray:
    return v_site @ rot.to_matrix(q_body).T


def _quantise(x: FloatArray, full_scale: FloatArray, bits: int) -> FloatArray:
    """Saturate at +-full scale and round to the ADC's LSB (2 full_scale / 2^bits)."""
    lsb = 2.0 * full_scale / 2**bits
    counts = np.clip(np.rint(x / lsb), -(2 ** (bits - 1)), 2 ** (bits - 1) - 1)
    return counts * lsb


def _scale_matrix(rng: np.random.Generator, gain_std: float, misalignment_rad: float) -> FloatArray:
    """Gain errors on the diagonal, small-angle axis misalignment off it."""
    m = np.eye(3) + rng.normal(0.0, misalignment_rad, (3, 3)) * (1 - np.eye(3))
    return np.diag(1.0 + rng.normal(0.0, gain_std, 3)) @ m


def vicon(truth: Truth, cfg: Mapping[str, Any], duration_s: float, rng: np.random.Generator) -> MarkerSeries:
    """Marker positions at the Vicon rate with white noise and occlusions (NaN gaps)."""
    rate = cfg["rate_hz"]
    n = int(math.floor(duration_s * rate + 1e-9)) + 1
    t = np.arange(n) / rate
    names = list(truth.markers_m)
    pos = np.stack([sample(truth.t_s, truth.markers_m[m], t) for m in names], axis=1)
    pos = pos + rng.normal(0.0, cfg["noise_m"], pos.shape)
    if cfg["occlusion_rate_hz"] > 0:
        for j in range(len(names)):
            for _ in range(rng.poisson(cfg["occlusion_rate_hz"] * duration_s)):
                start = rng.uniform(0.0, duration_s)
                length = rng.exponential(cfg["occlusion_mean_s"])
                pos[(t >= start) & (t < start + length), j] = np.nan
    return MarkerSeries(t, pos, names, frame="vicon_world", source="imubench simulate: vicon", clock="vicon")


@dataclass(frozen=True)
class DeviceTruth:
    """What the device's recording hides: its mounting, earth frame and clock."""

    q_body: FloatArray
    q_world: FloatArray
    earth: str
    clock: Clock
    info: Mapping[str, float]


def wb3(
    truth: Truth, cfg: Mapping[str, Any], duration_s: float, q_body: FloatArray, clock: Clock, rng: np.random.Generator
) -> tuple[ImuSeries, dict[str, list[float]]]:
    """Raw WB-3 gyro, accelerometer and magnetometer at its sample rate, in the WB-3 frame, and its gyro bias.

    The chain per sensor: the true signal in the device frame, the sensors' first-order
    bandwidths (and the gyros' 40 Hz RC filter), gain and axis-misalignment errors, bias
    (the gyro's with a random walk), white noise, then saturation and 12-bit quantisation.
    Samples are taken at ``k / rate_hz`` of the device clock; their stamps are those times.
    Returns the series and the true gyro bias (rad/s, WB-3 frame) at the first and last sample.
    """
    site = truth.sites["wb3"]
    fs = (len(truth.t_s) - 1) / (truth.t_s[-1] - truth.t_s[0])
    rate = cfg["rate_hz"]
    t_dev, t_true = clock.sample_times(rate, duration_s)
    n = len(t_dev)
    bits = int(cfg["bits"])
    misalign = math.radians(cfg["misalignment_deg"])
    gyr = _in_device_frame(q_body, site.gyr_rad_s)
    gyr = np.hstack([first_order_lowpass(gyr[:, j : j + 1], fs, [cfg["gyro_bandwidth_hz"][j], cfg["gyro_rc_hz"]]) for j in range(3)])
    acc = first_order_lowpass(_in_device_frame(q_body, site.acc_m_s2), fs, [cfg["acc_bandwidth_hz"]])
    mag = first_order_lowpass(_in_device_frame(q_body, site.mag_uT), fs, [cfg["mag_bandwidth_hz"]])
    gyr, acc, mag = np.split(sample(truth.t_s, np.hstack([gyr, acc, mag]), t_true), 3, axis=1)

    gyr_fs = np.radians(np.asarray(cfg["gyro_range_deg_s"], dtype=float))
    walk = math.radians(cfg["gyro_bias_walk_deg_s_sqrt_s"]) * math.sqrt(1.0 / rate)
    gyr_bias = rng.normal(0.0, math.radians(cfg["gyro_bias_deg_s"]), 3) + np.cumsum(rng.normal(0.0, walk, (n, 3)), axis=0)
    out = []
    for x, full_scale, noise_lsb, bias, gain in (
        (gyr, gyr_fs, cfg["gyro_noise_lsb"], gyr_bias, cfg["gyro_gain_error"]),
        (acc, np.full(3, cfg["acc_range_m_s2"]), cfg["acc_noise_lsb"], rng.normal(0.0, cfg["acc_bias_m_s2"], 3), cfg["acc_gain_error"]),
        (mag, np.full(3, cfg["mag_range_uT"]), cfg["mag_noise_lsb"], rng.normal(0.0, cfg["mag_bias_uT"], 3), cfg["mag_gain_error"]),
    ):
        lsb = 2.0 * full_scale / 2**bits
        measured = x @ _scale_matrix(rng, gain, misalign).T + bias + rng.normal(0.0, 1.0, (n, 3)) * noise_lsb * lsb
        out.append(_quantise(measured, full_scale, bits))
    stamps = clock.stamp(t_true, rng, "wb3") if clock.jitter_s > 0 else t_dev
    series = ImuSeries(stamps, out[0], out[1], out[2], frame="wb3_sensor", source="imubench simulate: wb3", clock="wb3")
    bias = {"gyro_bias_start_rad_s": gyr_bias[0].tolist(), "gyro_bias_end_rad_s": gyr_bias[-1].tolist()}
    return series, bias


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


def ic3(
    truth: Truth, cfg: Mapping[str, Any], duration_s: float, q_body: FloatArray, clock: Clock, rng: np.random.Generator
) -> tuple[AttitudeSeries, dict[str, float]]:
    """InertiaCube3 output as the host logs it: Euler angles of its own filter, read at irregular polls.

    Internally it samples its sensors at ``internal_rate_hz`` and runs
    :func:`imubench.estimators.ic3.euler_kf`. The host polls every ``poll_period_s`` of its
    clock, late by 1-2 periods with ``late_probability`` and stalled by 3-5 with
    ``stall_probability``; each read returns the newest internal sample at least
    ``latency_s`` old and is stamped by the host clock (offset, drift, jitter). Returns the
    series and the mean and std of the data's age at its stamp (seconds).
    """
    site = truth.sites["ic3"]
    dt = 1.0 / cfg["internal_rate_hz"]
    tau = rng.uniform(0.0, dt) + np.arange(0.0, duration_s, dt)
    tau = tau[tau <= duration_s]
    n = len(tau)
    signals = sample(truth.t_s, np.hstack([_in_device_frame(q_body, v) for v in (site.gyr_rad_s, site.acc_m_s2, site.mag_uT)]), tau)
    gyr, acc, mag = np.split(signals, 3, axis=1)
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
    ypr = euler_kf(dt, gyr, acc, mag, params)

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
