"""The WB-3 CAN protocol: ``wb3.dbc`` beside this file, read by cantools.

One sample of the WB-3 is four frames, sent in identifier order every 5 ms (200 Hz), each
carrying the 16-bit sample counter::

    0x100 WB3_Gyro   counter, gyro x/y/z          12-bit ADC counts (rad/s after scale, offset)
    0x101 WB3_Accel  counter, specific force x/y/z 12-bit counts (m/s^2)
    0x102 WB3_Mag    counter, field x/y/z          12-bit counts (microtesla)
    0x103 WB3_Quat   counter, on-board q_nwu_wb3, smallest-three (2 + 3 x 15 bits)
    0x110 WB3_Status counter, state, saturation flags, sample rate   every 20th sample

This module holds what the frames mean: the DBC, the sensors' counts and their SI units (the DBC's
scale and offset, applied here in numpy for whole arrays at once), the attitude's fields, the bus
load, a decoded sample and the decoder's counts. :mod:`imubench.io.wb3_frames` turns samples into
frames and frames into samples. The quaternion is sent as its three smallest components
(the largest, made positive, is recovered from the unit norm), which keeps the error
under 0.0086 deg everywhere on SO(3) (about 0.002 deg RMS), also near 180 deg rotations where sending x, y, z alone fails.

Neither module depends on python-can: frames are ``(arbitration_id, data)`` pairs, so
the simulator, the emulator, the recorder and the log reader share one encoder and one
decoder.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cantools
import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries

DBC_PATH = Path(__file__).with_name("wb3.dbc")
RATE_HZ = 200.0
BITRATE = 1_000_000
COUNTER_MOD = 1 << 16
STATUS_EVERY = 20
#: sensor name -> (message, signals), in the order the frames of one sample are sent
TRIADS = {
    "gyr": ("WB3_Gyro", ("GyroX", "GyroY", "GyroZ")),
    "acc": ("WB3_Accel", ("AccX", "AccY", "AccZ")),
    "mag": ("WB3_Mag", ("MagX", "MagY", "MagZ")),
}
QUAT = "WB3_Quat"
QUAT_SIGNALS = ("QuatA", "QuatB", "QuatC")
STATUS = "WB3_Status"
STATE_RUNNING = 1
#: frame names of the on-board attitude (``q_nwu_wb3``) and the sensor frame
EARTH = "wb3_onboard_nwu"
SENSOR = "wb3_sensor"

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]


@functools.cache
def database() -> Any:
    """The WB-3 DBC (cantools ``Database``), loaded once."""
    return cantools.database.load_file(str(DBC_PATH))


@dataclass(frozen=True)
class Triad:
    """One three-axis sensor on the wire: its message and the counts-to-SI conversion of each axis.

    Attributes:
        message: the DBC message name.
        signals: the three signal names (x, y, z).
        scale: SI units per count, per axis.
        zero: the raw count that means 0 (``-offset / scale``; 2048 for the WB-3's 12-bit ADCs).
        max_raw: the largest raw count.
    """

    message: str
    signals: tuple[str, str, str]
    scale: FloatArray
    zero: IntArray
    max_raw: int


@functools.cache
def triads() -> dict[str, Triad]:
    """``gyr``, ``acc``, ``mag`` -> their :class:`Triad`, read from the DBC."""
    out = {}
    for name, (message, signals) in TRIADS.items():
        sigs = [database().get_message_by_name(message).get_signal_by_name(s) for s in signals]
        scale = np.array([float(s.scale) for s in sigs])
        zero_f = np.array([-float(s.offset) / float(s.scale) for s in sigs])
        zero = np.rint(zero_f).astype(np.int64)
        if np.any(np.abs(zero_f - zero) > 1e-6) or len({s.length for s in sigs}) != 1:
            raise ImubenchError(f"{message}: expected offsets that are whole counts and one signal length", source=DBC_PATH)
        out[name] = Triad(message, signals, scale, zero, (1 << sigs[0].length) - 1)
    return out


def full_scale(sensor: str) -> FloatArray:
    """The positive full scale of each axis (SI units): the physical value of count ``zero``."""
    t = triads()[sensor]
    return t.zero * t.scale


def to_counts(values: FloatArray, sensor: str, *, quantise: bool = False, source: object = None) -> IntArray:
    """SI values (T, 3) -> raw counts; an error names the first sample off the grid or out of range.

    ``quantise=True`` rounds values between counts to the nearest one (a lossy conversion,
    never done silently); values beyond the range are always an error.
    """
    t = triads()[sensor]
    raw_f = np.asarray(values, dtype=float) / t.scale + t.zero
    raw = np.rint(raw_f)
    bad = ~np.isfinite(raw_f).all(axis=1) | (raw < 0).any(axis=1) | (raw > t.max_raw).any(axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        lo, hi = -t.zero * t.scale, (t.max_raw - t.zero) * t.scale
        raise ImubenchError(
            f"{sensor} sample {k}: {np.asarray(values)[k].tolist()} is outside the WB-3 range {lo.tolist()} .. {hi.tolist()}",
            source=source,
        )
    if not quantise:
        off = np.abs(raw_f - raw).max(axis=1) > 1e-6
        if off.any():
            k = int(np.flatnonzero(off)[0])
            raise ImubenchError(
                f"{sensor} sample {k}: {np.asarray(values)[k].tolist()} is not a whole number of WB-3 counts"
                f" ({t.scale.tolist()} per count): pass quantise=True to round",
                source=source,
            )
    return raw.astype(np.int64)


def to_physical(raw: IntArray, sensor: str) -> FloatArray:
    """Raw counts (T, 3) -> SI values: ``(raw - zero) * scale`` (the DBC's ``raw * scale + offset``)."""
    t = triads()[sensor]
    return (np.asarray(raw, dtype=np.int64) - t.zero) * t.scale


def _quat_scale() -> float:
    return float(database().get_message_by_name(QUAT).get_signal_by_name(QUAT_SIGNALS[0]).scale)


def quat_to_fields(q_wxyz: FloatArray) -> tuple[IntArray, IntArray]:
    """Unit quaternions (T, 4) -> (index of the largest component, the other three as raw counts)."""
    q = np.asarray(q_wxyz, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    largest = np.argmax(np.abs(q), axis=1)
    q = q * np.where(q[np.arange(len(q)), largest] < 0, -1.0, 1.0)[:, None]
    rest = np.array([[j for j in range(4) if j != i] for i in range(4)])[largest]
    small = np.take_along_axis(q, rest, axis=1)
    return largest.astype(np.int64), np.rint(small / _quat_scale()).astype(np.int64)


def fields_to_quat(largest: IntArray, small: IntArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """The inverse of :func:`quat_to_fields`: quaternions (T, 4) and which rows were valid.

    A row whose three components have a norm above 1 (or a largest component smaller than
    another) cannot come from a unit quaternion: it is marked invalid, and its row is NaN.
    """
    largest = np.asarray(largest, dtype=np.int64)
    s = np.asarray(small, dtype=float).reshape(-1, 3) * _quat_scale()
    big2 = 1.0 - np.sum(s * s, axis=1)
    valid = (largest >= 0) & (largest <= 3) & (big2 >= -1e-9)
    big = np.sqrt(np.clip(big2, 0.0, None))
    valid &= big >= np.abs(s).max(axis=1) - 2 * _quat_scale()
    q = np.full((len(largest), 4), np.nan)
    for i in range(4):
        rows = valid & (largest == i)
        rest = [j for j in range(4) if j != i]
        q[np.ix_(rows, [i])] = big[rows, None]
        q[np.ix_(rows, rest)] = s[rows]
    q[valid] /= np.linalg.norm(q[valid], axis=1, keepdims=True)
    return q, valid


def saturation_flags(counts: dict[str, IntArray]) -> dict[str, NDArray[np.bool_]]:
    """Per sample and sensor: any axis at its lowest or highest count."""
    return {name: ((c <= 0) | (c >= triads()[name].max_raw)).any(axis=1) for name, c in counts.items()}


def frame_bits(dlc: int) -> int:
    """Worst-case length of a classic CAN data frame with an 11-bit identifier, in bit times.

    44 bits of frame outside the data, the data, the worst-case stuff bits over the 34 + 8 dlc
    bits that stuffing applies to (one per 4 after the first), and the 3-bit interframe space.
    """
    return 44 + 8 * dlc + (34 + 8 * dlc - 1) // 4 + 3


def bus_load(rate_hz: float = RATE_HZ, bitrate: int = BITRATE, *, with_attitude: bool = True, status_every: int = STATUS_EVERY) -> float:
    """Worst-case fraction of the bus that the WB-3 occupies at ``rate_hz`` on ``bitrate`` bit/s."""
    db = database()
    per_sample = sum(frame_bits(db.get_message_by_name(m).length) for m, _ in TRIADS.values())
    if with_attitude:
        per_sample += frame_bits(db.get_message_by_name(QUAT).length)
    per_sample += frame_bits(db.get_message_by_name(STATUS).length) / status_every
    return per_sample * rate_hz / bitrate


@dataclass(frozen=True)
class Wb3Sample:
    """One decoded sample.

    Attributes:
        seq: the sample counter, unwrapped (it keeps counting past 65535).
        t_s: host receive time of the sample's first frame (seconds, the host's clock).
        raw: ``gyr``, ``acc``, ``mag`` -> the three raw counts.
        quat: (largest, a, b, c) of the on-board attitude, or None if it was not sent or lost.
    """

    seq: int
    t_s: float
    raw: dict[str, tuple[int, int, int]]
    quat: tuple[int, int, int, int] | None = None


@dataclass
class DecodeStats:
    """What a :class:`~imubench.io.wb3_frames.Decoder` saw; every frame that did not become part of a sample is counted.

    Attributes:
        frames: frames fed in (data, error and remote frames).
        samples: complete samples decoded.
        dropped_samples: samples missing altogether (counter jumps).
        incomplete_samples: samples with a raw frame missing (not emitted).
        missing_frames: frames missing from the samples that were seen (incomplete samples,
            samples without their attitude frame).
        late_frames: frames for a sample already closed (duplicates, out of order), ignored.
        unknown_ids: identifier -> count of frames the DBC does not define.
        malformed: message name -> frames of the wrong length or that cantools cannot decode.
        error_frames, remote_frames: CAN error and remote frames.
        invalid_quaternions: attitude frames that cannot be a unit quaternion.
        saturated: status frames that reported a saturated sensor.
        state_changes: (host time, state name) whenever the status frame's state changed.
        gaps: (host time before, host time after, samples missing) for every counter jump.
    """

    frames: int = 0
    samples: int = 0
    dropped_samples: int = 0
    incomplete_samples: int = 0
    missing_frames: int = 0
    late_frames: int = 0
    unknown_ids: dict[int, int] = field(default_factory=dict)
    malformed: dict[str, int] = field(default_factory=dict)
    error_frames: int = 0
    remote_frames: int = 0
    invalid_quaternions: int = 0
    saturated: int = 0
    state_changes: list[tuple[float, str]] = field(default_factory=list)
    gaps: list[tuple[float, float, int]] = field(default_factory=list)
    frames_per_sample: int = 3

    @property
    def lost_frames(self) -> int:
        """Frames the device sent that did not arrive, estimated from the counter."""
        return self.dropped_samples * self.frames_per_sample + self.missing_frames

    def as_dict(self) -> dict[str, Any]:
        return {
            "frames": self.frames,
            "samples": self.samples,
            "lost_frames": self.lost_frames,
            "dropped_samples": self.dropped_samples,
            "incomplete_samples": self.incomplete_samples,
            "missing_frames": self.missing_frames,
            "late_frames": self.late_frames,
            "unknown_ids": {f"0x{k:03X}": v for k, v in sorted(self.unknown_ids.items())},
            "malformed": dict(self.malformed),
            "error_frames": self.error_frames,
            "remote_frames": self.remote_frames,
            "invalid_quaternions": self.invalid_quaternions,
            "saturated_status_frames": self.saturated,
            "state_changes": [list(s) for s in self.state_changes],
            "gaps": [list(g) for g in self.gaps],
        }


def samples_to_arrays(samples: list[Wb3Sample]) -> dict[str, NDArray]:
    """Decoded samples -> ``seq``, ``t_s``, raw ``gyr``/``acc``/``mag`` counts and ``quat`` fields (NaN-free;
    ``has_quat`` marks the samples that carried their attitude)."""
    n = len(samples)
    out: dict[str, NDArray] = {
        "seq": np.fromiter((s.seq for s in samples), np.int64, n),
        "t_s": np.fromiter((s.t_s for s in samples), float, n),
    }
    for name in TRIADS:
        out[name] = np.array([s.raw[name] for s in samples], dtype=np.int64).reshape(n, 3)
    out["has_quat"] = np.fromiter((s.quat is not None for s in samples), bool, n)
    out["quat"] = np.array([s.quat if s.quat is not None else (0, 0, 0, 0) for s in samples], dtype=np.int64).reshape(n, 4)
    return out


def to_series(
    arrays: dict[str, NDArray], *, source: str = "", clock: str = "wb3", stats: DecodeStats | None = None
) -> tuple[ImuSeries, AttitudeSeries | None]:
    """The raw IMU stream (WB-3 sensor frame, SI units) and the on-board attitude ``q_nwu_wb3`` (if sent).

    Attitude frames that cannot hold a unit quaternion are left out and counted in ``stats``."""
    imu = ImuSeries(
        arrays["t_s"], to_physical(arrays["gyr"], "gyr"), to_physical(arrays["acc"], "acc"), to_physical(arrays["mag"], "mag"),
        frame=SENSOR, source=source, clock=clock,
    )
    has = arrays["has_quat"]
    if has.sum() < 2:
        return imu, None
    q, valid = fields_to_quat(arrays["quat"][has, 0], arrays["quat"][has, 1:])
    if stats is not None:
        stats.invalid_quaternions += int((~valid).sum())
    if valid.sum() < 2:
        return imu, None
    attitude = AttitudeSeries(arrays["t_s"][has][valid], q[valid], parent=EARTH, child=SENSOR, source=source, clock=clock)
    return imu, attitude


def series_to_counts(imu: ImuSeries, *, quantise: bool = False) -> dict[str, IntArray]:
    """An :class:`ImuSeries` in SI units -> raw counts of each sensor (the WB-3 needs a magnetometer)."""
    if imu.mag_uT is None:
        raise ImubenchError("the WB-3 protocol carries a magnetometer: this IMU stream has none", source=imu.source)
    values = {"gyr": imu.gyr_rad_s, "acc": imu.acc_m_s2, "mag": imu.mag_uT}
    return {name: to_counts(v, name, quantise=quantise, source=imu.source) for name, v in values.items()}
