"""The WB-3's frames (:mod:`imubench.io.wb3_protocol` says what they mean): samples into frames, frames into samples.

Frames are packed from the DBC's layout (cantools reads it) with numpy, whole recordings at
once (:func:`encode_bulk`; :func:`encode_samples` hands them out a sample at a time), and
unpacked the same way for whole logs (:func:`decode_bulk`); the streaming :class:`Decoder`
decodes a frame at a time with cantools (``decode`` with ``scaling=False``, so the integers
are the ADC counts). Tests hold the packing and unpacking equal to cantools'.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import cantools
import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.io.wb3_protocol import (
    COUNTER_MOD,
    DBC_PATH,
    QUAT,
    RATE_HZ,
    STATE_RUNNING,
    STATUS,
    STATUS_EVERY,
    TRIADS,
    DecodeStats,
    FloatArray,
    IntArray,
    Wb3Sample,
    database,
    saturation_flags,
)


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
        counts: ``gyr``, ``acc``, ``mag`` raw counts (T, 3) each (from :func:`~imubench.io.wb3_protocol.to_counts`).
        quat: the on-board attitude as :func:`~imubench.io.wb3_protocol.quat_to_fields` gives it, or None to send no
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
    """What :class:`Decoder` makes of ``frames`` (the :func:`~imubench.io.wb3_protocol.samples_to_arrays` arrays and the stats), computed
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
