"""The WB-3 CAN protocol: ``wb3.dbc`` beside this file, read by cantools.

One sample of the WB-3 is four frames, sent in identifier order every 5 ms (200 Hz), each
carrying the 16-bit sample counter::

    0x100 WB3_Gyro   counter, gyro x/y/z          12-bit ADC counts (rad/s after scale, offset)
    0x101 WB3_Accel  counter, specific force x/y/z 12-bit counts (m/s^2)
    0x102 WB3_Mag    counter, field x/y/z          12-bit counts (microtesla)
    0x103 WB3_Quat   counter, on-board q_nwu_wb3, smallest-three (2 + 3 x 15 bits)
    0x110 WB3_Status counter, state, saturation flags, sample rate   every 20th sample

Frames are packed from the DBC's layout (cantools reads it) with numpy, whole recordings at
once (:func:`encode_bulk`; :func:`encode_samples` hands them out a sample at a time), and
unpacked the same way for whole logs (:func:`decode_bulk`); the streaming :class:`Decoder`
decodes a frame at a time with cantools (``decode`` with ``scaling=False``, so the integers
are the ADC counts). Tests hold the packing and unpacking equal to cantools'. The DBC's scale
and offset turn counts into SI units here, in numpy, for whole arrays at once. The quaternion is sent as its three smallest components
(the largest, made positive, is recovered from the unit norm), which keeps the error
under 0.0086 deg everywhere on SO(3) (about 0.002 deg RMS), also near 180 deg rotations where sending x, y, z alone fails.

This module has no python-can dependency: frames are ``(arbitration_id, data)`` pairs, so
the simulator, the emulator, the recorder and the log reader share one encoder and one
decoder (:class:`Decoder`).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterator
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


def encode_samples(
    counts: dict[str, IntArray],
    quat: tuple[IntArray, IntArray] | None = None,
    *,
    first_counter: int = 0,
    rate_hz: float = RATE_HZ,
    status_every: int = STATUS_EVERY,
) -> Iterator[list[tuple[int, bytes]]]:
    """The frames of each sample, ``[(arbitration_id, data), ...]`` in sending order, a sample at a time (for a
    sender that paces them: the emulator): :func:`encode_bulk`'s frames, grouped by sample. The encoding is done
    when the first sample is asked for.

    Args:
        counts: ``gyr``, ``acc``, ``mag`` raw counts (T, 3) each (from :func:`to_counts`).
        quat: the on-board attitude as :func:`quat_to_fields` gives it, or None to send no
            attitude frames.
        first_counter: sample counter of the first sample (sample k has ``first_counter + k``).
        rate_hz: sample rate written in the status frames.
        status_every: a status frame follows every ``status_every``-th sample.
    """
    sample, ids, data, dlc = encode_bulk(counts, quat, first_counter=first_counter, rate_hz=rate_hz, status_every=status_every)
    payload, ids_l, dlc_l = data.tobytes(), ids.tolist(), dlc.tolist()
    bounds = np.searchsorted(sample, np.arange(len(counts["gyr"]) + 1)).tolist()
    for lo, hi in itertools.pairwise(bounds):
        yield [(ids_l[j], payload[8 * j : 8 * j + dlc_l[j]]) for j in range(lo, hi)]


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
    """What a :class:`Decoder` saw; every frame that did not become part of a sample is counted.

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


class Decoder:
    """Frames in, samples out: a streaming decoder of the WB-3 protocol.

    Feed every received frame to :meth:`feed`; it returns the sample that the frame closed
    (the frames of one sample share a counter, so a new counter closes the previous sample),
    or None. :meth:`flush` closes the last one. Frames that are not WB-3 frames, malformed,
    duplicated or late are counted in :attr:`stats`, never turned into samples; a sample
    with a raw frame missing is counted and dropped rather than emitted half-filled.

    The 16-bit counter is unwrapped with the host time: after a gap, the jump that is
    closest to ``elapsed * rate_hz`` samples is taken (the rate is updated from status frames).
    """

    def __init__(self, rate_hz: float = RATE_HZ) -> None:
        self.rate_hz = rate_hz
        self.stats = DecodeStats()
        db = database()
        self._by_id = {m.frame_id: m for m in db.messages}
        self._sensor_of = {db.get_message_by_name(m).frame_id: name for name, (m, _) in TRIADS.items()}
        self._quat_id = db.get_message_by_name(QUAT).frame_id
        self._status_id = db.get_message_by_name(STATUS).frame_id
        self._choices = db.get_message_by_name(STATUS).get_signal_by_name("State").choices or {}
        self._state: int | None = None
        self._kinds_seen: set[int] = set()
        self._group: dict[int, dict[str, int]] = {}
        self._group_counter: int | None = None
        self._group_t = 0.0
        self._last_seq: int | None = None
        self._last_t = 0.0

    def feed(
        self, t_s: float, arbitration_id: int, data: bytes, *, is_extended_id: bool = False,
        is_error_frame: bool = False, is_remote_frame: bool = False,
    ) -> Wb3Sample | None:
        """Take one frame (host receive time ``t_s``, seconds); the sample it closed, if any."""
        st = self.stats
        st.frames += 1
        if is_error_frame:
            st.error_frames += 1
            return None
        if is_remote_frame:
            st.remote_frames += 1
            return None
        msg = None if is_extended_id else self._by_id.get(arbitration_id)
        if msg is None:
            st.unknown_ids[arbitration_id] = st.unknown_ids.get(arbitration_id, 0) + 1
            return None
        if len(data) != msg.length:
            st.malformed[msg.name] = st.malformed.get(msg.name, 0) + 1
            return None
        try:
            fields = msg.decode(bytes(data), scaling=False, decode_choices=False)
        except (cantools.database.errors.DecodeError, ValueError) as _:
            st.malformed[msg.name] = st.malformed.get(msg.name, 0) + 1
            return None
        counter = int(fields["Counter"])
        closed = None
        if counter != self._group_counter:
            if self._group_counter is not None and self._is_late(counter, t_s):
                st.late_frames += 1
                return None
            closed = self._close()
            self._group_counter, self._group_t, self._group = counter, t_s, {}
        if arbitration_id in self._group:
            st.late_frames += 1
            return closed
        self._group[arbitration_id] = fields
        if arbitration_id != self._status_id:
            self._kinds_seen.add(arbitration_id)
        else:
            self._status(fields, t_s)
        return closed

    def flush(self) -> Wb3Sample | None:
        """Close the sample in progress (at the end of a log or a recording)."""
        sample = self._close()
        self._group_counter, self._group = None, {}
        return sample

    def _is_late(self, counter: int, t_s: float) -> bool:
        """A frame whose counter is behind the sample in progress (not a wrap after a long gap)."""
        half = COUNTER_MOD // 2
        d = (counter - self._group_counter + half) % COUNTER_MOD - half
        return d < 0 and (t_s - self._group_t) * self.rate_hz < half

    def _status(self, fields: dict[str, int], t_s: float) -> None:
        rate = int(fields["SampleRate"])
        if rate > 0:
            self.rate_hz = float(rate)
        if fields["SatGyro"] or fields["SatAccel"] or fields["SatMag"]:
            self.stats.saturated += 1
        state = int(fields["State"])
        if state != self._state:
            self.stats.state_changes.append((t_s, str(self._choices.get(state, state))))
            self._state = state

    def _unwrap(self, counter: int, t_s: float) -> int | None:
        """The unwrapped counter; None for a counter at or behind the last sample's."""
        if self._last_seq is None:
            return counter
        step = (counter - self._last_seq) % COUNTER_MOD
        expected = (t_s - self._last_t) * self.rate_hz
        if step == 0 or (step > COUNTER_MOD // 2 and expected < COUNTER_MOD // 2):
            return None
        k = max(0, math.floor((expected - step) / COUNTER_MOD + 0.5))
        return self._last_seq + step + k * COUNTER_MOD

    def _close(self) -> Wb3Sample | None:
        if self._group_counter is None:
            return None
        st, group = self.stats, self._group
        raw_ids = [i for i in self._sensor_of if i in group]
        expected_ids = {i for i in self._kinds_seen if i != self._status_id}
        st.frames_per_sample = max(st.frames_per_sample, len(expected_ids))
        if not raw_ids:  # only a status frame: not a sample
            return None
        seq = self._unwrap(self._group_counter, self._group_t)
        if seq is None:
            st.late_frames += len(group)
            return None
        if self._last_seq is not None and seq - self._last_seq > 1:
            missing = seq - self._last_seq - 1
            st.dropped_samples += missing
            st.gaps.append((self._last_t, self._group_t, missing))
        self._last_seq, self._last_t = seq, self._group_t
        st.missing_frames += len(expected_ids - set(group))
        if len(raw_ids) < len(self._sensor_of):
            st.incomplete_samples += 1
            return None
        raw = {self._sensor_of[i]: (group[i][s[0]], group[i][s[1]], group[i][s[2]])
               for i in raw_ids for s in [TRIADS[self._sensor_of[i]][1]]}
        quat = None
        if self._quat_id in group:
            f = group[self._quat_id]
            quat = (int(f["QuatLargest"]), int(f["QuatA"]), int(f["QuatB"]), int(f["QuatC"]))
        st.samples += 1
        return Wb3Sample(seq, self._group_t, raw, quat)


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


# ---------------------------------------------------------------------------------------------
# Bulk: whole logs at once. The DBC's layout (cantools still reads it) unpacks and packs every
# signal of every frame with numpy; the sample grouping of :class:`Decoder` is done with arrays
# when the log is regular (every sample's frames together, counters consecutive), and by the
# streaming decoder when it is not. Tests hold both equal to cantools and to the decoder.
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Frames:
    """CAN frames as arrays (one row per frame, in log order).

    Attributes:
        t_s: receive times, seconds.
        ids: arbitration identifiers.
        data: payload bytes, (N, 8) ``uint8``, zero beyond ``dlc``.
        dlc: payload lengths.
        extended, error, remote: the frame flags.
    """

    t_s: FloatArray
    ids: IntArray
    data: NDArray[np.uint8]
    dlc: IntArray
    extended: NDArray[np.bool_]
    error: NDArray[np.bool_]
    remote: NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.t_s)

    def messages(self) -> Iterator[tuple[float, int, bytes, bool, bool, bool]]:
        """Each frame as ``(t_s, id, data, extended, error, remote)`` (for the streaming decoder)."""
        data = self.data.tobytes()
        for k, (t, i, n, e, err, r) in enumerate(zip(self.t_s.tolist(), self.ids.tolist(), self.dlc.tolist(), self.extended.tolist(),
                                                     self.error.tolist(), self.remote.tolist())):
            yield t, i, data[8 * k : 8 * k + n], e, err, r


@functools.cache
def bulk_layout(message: str) -> tuple[tuple[str, int, int, bool], ...]:
    """``(signal, start bit, length, signed)`` of each signal of ``message``, from the DBC: the layout the
    bulk packer and unpacker use. Only little-endian integer signals without multiplexing (the WB-3's)."""
    msg = database().get_message_by_name(message)
    out = []
    for s in msg.signals:
        if s.byte_order != "little_endian" or s.is_float or s.is_multiplexer or s.multiplexer_ids:
            raise ImubenchError(f"{message}.{s.name}: bulk decoding handles little-endian integer signals only", source=DBC_PATH)
        out.append((s.name, int(s.start), int(s.length), bool(s.is_signed)))
    return tuple(out)


def _words(data: NDArray[np.uint8]) -> NDArray[np.uint64]:
    """Each frame's 8 payload bytes as one little-endian 64-bit word."""
    return np.ascontiguousarray(data, dtype=np.uint8).reshape(-1, 8).view("<u8").ravel()


def unpack(message: str, data: NDArray[np.uint8]) -> dict[str, IntArray]:
    """Every signal of ``message`` (raw integers, as cantools ``decode(scaling=False)`` gives them; 32-bit where
    they fit) from the payloads ``data`` ((N, 8) ``uint8``) of its frames."""
    word = _words(data)
    out = {}
    for name, start, length, signed in bulk_layout(message):
        raw = ((word >> np.uint64(start)) & np.uint64((1 << length) - 1)).astype(np.int32 if length < 32 else np.int64)
        if signed:
            raw = np.where(raw >= (1 << (length - 1)), raw - (1 << length), raw)
        out[name] = raw
    return out


def pack(message: str, fields: dict[str, Any]) -> NDArray[np.uint8]:
    """The payloads ((N, 8) ``uint8``) of ``message`` frames carrying the raw integer ``fields`` (arrays of
    one length, or scalars), as cantools ``encode(scaling=False)`` packs them; a value that does not fit
    its signal is an error."""
    n = max((np.size(v) for v in fields.values()), default=0)
    word = np.zeros(n, dtype=np.uint64)
    for name, start, length, signed in bulk_layout(message):
        v = np.broadcast_to(np.asarray(fields[name], dtype=np.int64), (n,))
        lo, hi = (-(1 << (length - 1)), (1 << (length - 1)) - 1) if signed else (0, (1 << length) - 1)
        bad = (v < lo) | (v > hi)
        if bad.any():
            k = int(np.argmax(bad))
            raise ImubenchError(f"{message}.{name} frame {k}: {int(v[k])} does not fit in {length} bits (range {lo}..{hi})")
        word |= (v & ((1 << length) - 1)).astype(np.uint64) << np.uint64(start)
    return word.astype("<u8").view(np.uint8).reshape(n, 8)


def encode_bulk(counts: dict[str, IntArray], quat: tuple[IntArray, IntArray] | None = None, *, first_counter: int = 0,
                rate_hz: float = RATE_HZ, status_every: int = STATUS_EVERY) -> tuple[IntArray, IntArray, NDArray[np.uint8], IntArray]:
    """The frames of the samples, all at once: per frame its sample index, identifier, payload ((F, 8) ``uint8``)
    and length, in sending order. Sample k sends gyro, accelerometer and magnetometer frames with counter
    ``first_counter + k`` (mod 2^16), then its attitude frame (with ``quat``), then, every ``status_every``-th
    sample, a status frame that flags the sensors saturated since the previous one (see :func:`encode_samples`)."""
    db = database()
    n = len(counts["gyr"])
    k = np.arange(n, dtype=np.int64)
    counter = (first_counter + k) % COUNTER_MOD
    kinds: list[tuple[int, int, NDArray[np.uint8], IntArray]] = []  # (order within a sample, id, payloads, sample indices)
    for order, (name, (message, signals)) in enumerate(TRIADS.items()):
        c = np.asarray(counts[name], dtype=np.int64)
        payload = pack(message, {"Counter": counter, signals[0]: c[:, 0], signals[1]: c[:, 1], signals[2]: c[:, 2]})
        kinds.append((order, db.get_message_by_name(message).frame_id, payload, k))
    if quat is not None:
        largest, small = (np.asarray(a, dtype=np.int64) for a in quat)
        payload = pack(QUAT, {"Counter": counter, "QuatLargest": largest, "QuatA": small[:, 0], "QuatB": small[:, 1], "QuatC": small[:, 2]})
        kinds.append((3, db.get_message_by_name(QUAT).frame_id, payload, k))
    closes = np.flatnonzero((first_counter + k) % status_every == status_every - 1)
    if len(closes):
        sat = saturation_flags(counts)
        block = (first_counter + k) // status_every  # the status frame reports its block of samples
        seen = {name: np.bincount(block, weights=flags.astype(float), minlength=int(block.max()) + 1) > 0 for name, flags in sat.items()}
        b = block[closes]
        payload = pack(STATUS, {"Counter": counter[closes], "State": STATE_RUNNING, "SampleRate": round(rate_hz),
                                "SatGyro": seen["gyr"][b].astype(np.int64), "SatAccel": seen["acc"][b].astype(np.int64),
                                "SatMag": seen["mag"][b].astype(np.int64)})
        kinds.append((4, db.get_message_by_name(STATUS).frame_id, payload, closes))
    sample = np.concatenate([kk for _, _, _, kk in kinds])
    order = np.concatenate([np.full(len(kk), o) for o, _, _, kk in kinds])
    ids = np.concatenate([np.full(len(kk), i, dtype=np.int64) for _, i, _, kk in kinds])
    data = np.concatenate([p for _, _, p, _ in kinds])
    perm = np.lexsort((order, sample))
    ids = ids[perm]
    return sample[perm], ids, data[perm], _lengths_of(ids)


def _lengths_of(ids: IntArray) -> IntArray:
    """The DBC length of each identifier's message (-1 for an identifier it does not define)."""
    out = np.full(len(ids), -1, dtype=np.int64)
    for m in database().messages:
        out[ids == m.frame_id] = m.length
    return out


def decode_stream(frames: Frames) -> tuple[list[Wb3Sample], DecodeStats]:
    """Every sample a :class:`Decoder` makes of ``frames``, fed one by one (any log: gaps, damaged and foreign
    frames included), and its counts."""
    decoder = Decoder()
    samples = []
    for t, frame_id, data, ext, err, rtr in frames.messages():
        sample = decoder.feed(t, frame_id, data, is_extended_id=ext, is_error_frame=err, is_remote_frame=rtr)
        if sample is not None:
            samples.append(sample)
    last = decoder.flush()
    if last is not None:
        samples.append(last)
    return samples, decoder.stats


def decode_bulk(frames: Frames) -> tuple[dict[str, NDArray], DecodeStats] | None:
    """What :class:`Decoder` makes of ``frames`` (the :func:`samples_to_arrays` arrays and the stats), computed
    with arrays, for a log without gaps: only WB-3 frames of the right lengths, each sample's frames together
    and each identifier once in it, counters consecutive (samples missing a frame are counted as the decoder
    counts them). None for any other log: the streaming decoder then decodes it frame by frame."""
    db = database()
    n = len(frames)
    if n == 0 or frames.extended.any() or frames.error.any() or frames.remote.any():
        return None
    names = {m.frame_id: m.name for m in db.messages}
    if (frames.dlc != _lengths_of(frames.ids)).any():
        return None  # an identifier the DBC does not define, or a frame of the wrong length
    fields: dict[int, dict[str, IntArray]] = {}
    rows: dict[int, IntArray] = {}
    counter = np.empty(n, dtype=np.int32)  # 16-bit counters, 32-bit indices: a long log's arrays stay small
    for frame_id in [m.frame_id for m in db.messages if (frames.ids == m.frame_id).any()]:  # (every identifier is the DBC's)
        idx = np.flatnonzero(frames.ids == frame_id).astype(np.int32 if n < 2**31 else np.int64)
        rows[frame_id] = idx
        fields[frame_id] = unpack(names[frame_id], frames.data[idx])
        counter[idx] = fields[frame_id]["Counter"]
    start = np.empty(n, dtype=bool)
    start[0] = True
    np.not_equal(counter[1:], counter[:-1], out=start[1:])
    group = np.cumsum(start, dtype=np.int32 if n < 2**31 else np.int64) - 1
    n_groups = int(group[-1]) + 1
    first = np.flatnonzero(start)
    del start
    counter = counter.astype(np.int64)[first]  # one per sample from here on
    if n_groups > 1 and ((np.diff(counter) % COUNTER_MOD != 1).any() or (np.diff(frames.t_s[first]) > 30.0).any()):
        return None  # a gap, a late or repeated sample: the streaming decoder's unwrapping decides
    sensor_ids = [db.get_message_by_name(m).frame_id for m, _ in TRIADS.values()]
    quat_id, status_id = db.get_message_by_name(QUAT).frame_id, db.get_message_by_name(STATUS).frame_id
    present = {}
    for frame_id, idx in rows.items():
        count = np.bincount(group[idx], minlength=n_groups)
        if count.max() > 1:
            return None  # an identifier twice in one sample: a late or repeated frame
        present[frame_id] = count > 0
    none = np.zeros(n_groups, dtype=bool)
    raw_present = np.stack([present.get(i, none) for i in sensor_ids])
    if not raw_present.any(axis=0).all():
        return None  # a sample of status frames only
    complete = raw_present.all(axis=0)
    # what the decoder expects at each sample's close: every identifier seen so far (the status frame aside)
    missing = np.zeros(n_groups, dtype=np.int64)
    expected_count = np.zeros(n_groups, dtype=np.int64)
    for frame_id in [*sensor_ids, quat_id]:
        if frame_id in present:
            seen = np.cumsum(present[frame_id]) > 0
            expected_count += seen
            missing += seen & ~present[frame_id]
    emit = np.flatnonzero(complete)
    frame_of = {frame_id: np.full(n_groups, -1, dtype=np.int32 if len(frames) < 2**31 else np.int64) for frame_id in rows}
    for frame_id, idx in rows.items():
        frame_of[frame_id][group[idx]] = np.arange(len(idx))
    seq = counter[0] + np.arange(n_groups, dtype=np.int64)
    out: dict[str, NDArray] = {"seq": seq[emit], "t_s": frames.t_s[first][emit].astype(float)}
    for (name, (_, signals)), frame_id in zip(TRIADS.items(), sensor_ids):
        f, at = fields[frame_id], frame_of[frame_id][emit]
        out[name] = np.column_stack([f[sig][at] for sig in signals]).astype(np.int64)
    has_quat = present.get(quat_id, none)[emit]
    out["has_quat"] = has_quat
    out["quat"] = np.zeros((len(emit), 4), dtype=np.int64)
    if quat_id in rows:
        f, at = fields[quat_id], frame_of[quat_id][emit][has_quat]
        out["quat"][has_quat] = np.column_stack([f["QuatLargest"][at], f["QuatA"][at], f["QuatB"][at], f["QuatC"][at]])
    st = DecodeStats(frames=n, samples=len(emit), incomplete_samples=int((~complete).sum()), missing_frames=int(missing.sum()),
                     frames_per_sample=max(3, int(expected_count.max())))
    if status_id in rows:
        f, t = fields[status_id], frames.t_s[rows[status_id]]
        st.saturated = int(((f["SatGyro"] != 0) | (f["SatAccel"] != 0) | (f["SatMag"] != 0)).sum())
        choices = db.get_message_by_name(STATUS).get_signal_by_name("State").choices or {}
        state = f["State"]
        changed = np.concatenate([[True], state[1:] != state[:-1]])
        st.state_changes = [(float(tt), str(choices.get(int(s), int(s)))) for tt, s in zip(t[changed], state[changed])]
    return out, st
