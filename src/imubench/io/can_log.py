"""WB-3 CAN logs: any log python-can reads (BLF, ASC, python-can CSV, candump .log, ...),
decoded with the WB-3 DBC (:mod:`imubench.io.wb3_protocol`).

Streams: ``imu`` (an :class:`ImuSeries`: raw gyro, specific force and field in the WB-3
sensor frame, SI units) and, when the log carries attitude frames, ``attitude`` (the
on-board EKF's ``q_nwu_wb3``, an :class:`AttitudeSeries`). Timestamps are the log's: host
receive times of each sample's first frame. Everything the decoder counted (lost frames
from the sample counter, malformed or unknown frames, error frames, gaps) is in the
recording's ``metadata["wb3_can"]``.

Timestamps by log format (python-can 4.6, checked here):

* BLF: nanosecond offsets from a start time truncated to the millisecond, stored in the
  header as a calendar time, so only times after 1990 keep their absolute value; the header
  is written when the writer stops, so a killed writer leaves times relative to the first
  frame (``metadata["wb3_can"]["absolute_time"]`` is then False).
* ASC: microseconds relative to a local-time date header.
* python-can CSV: the exact float (the simulator writes this, so its clocks round-trip).

A text log whose last line has no newline (a writer killed mid-line) is read without that
line; ``metadata["wb3_can"]["truncated_last_line"]`` is the number of that line (else False), and a
``truncated`` data-health finding says so (:mod:`imubench.health`).
"""

from __future__ import annotations

import binascii
import dataclasses
import functools
import io as _io
import os
import re
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, Recording
from imubench.io.format import Format, by_head
from imubench.io.tables import arrow_values, count_newlines, cut_short

if TYPE_CHECKING:
    import can

    from imubench.io.wb3_frames import Frames

# python-can and cantools (0.16 s to import) are imported by the functions that read or write a log,
# not by ``import imubench.io``: a command that reads no CAN log does not pay for them.

NAME = "wb3-can"
STREAM = "imu"
ATTITUDE_STREAM = "attitude"


@functools.cache
def _asc_writer() -> type:
    """python-can's ASC writer with the header's milliseconds written as three digits, as CANoe writes
    them: python-can 4.6 writes 5 ms as ``:20.5``, which every reader (its own too) takes for 500 ms."""
    import can

    class _AscWriter(can.ASCWriter):
        def _format_header_datetime(self, dt: Any) -> str:
            return dt.strftime(self.FORMAT_DATE.format(f"{dt.microsecond // 1000 % 1000:03d}"))

    return _AscWriter


#: A ``date`` or ``begin triggerblock`` time whose milliseconds have fewer than three digits.
_SHORT_MSEC = re.compile(r"^((?:date|begin\s+triggerblock)\s.*?\d\d:\d\d:\d\d)\.(\d{1,2})(?=\s)", re.IGNORECASE | re.MULTILINE)


def _pad_asc_milliseconds(text: str) -> str:
    """ASC times written by python-can before the fix: ``.5`` is 5 ms (it writes the millisecond count
    unpadded), which strptime's ``%f`` would read as 500 ms; padded to ``.005``."""
    return _SHORT_MSEC.sub(lambda m: f"{m.group(1)}.{int(m.group(2)):03d}", text)


#: suffix -> (python-can writer: its name in ``can``, or a class; binary?)
WRITERS: dict[str, tuple[str | type, bool]] = {
    ".blf": ("BLFWriter", True),
    ".asc": ("_AscWriter", False),
    ".csv": ("CSVWriter", False),
    ".log": ("CanutilsLogWriter", False),
}
_READERS = {".blf": "BLFReader", ".asc": "ASCReader", ".csv": "CSVReader", ".log": "CanutilsLogReader"}
#: the WB-3's bit rate (:data:`imubench.io.wb3_protocol.BITRATE`; a test holds the two equal)
BITRATE = 1_000_000


def _can_class(name: str | type) -> type:
    import can

    if not isinstance(name, str):
        return name
    return _asc_writer() if name == "_AscWriter" else getattr(can, name)


BLF_MIN_TIME_S = 631152000.0
_CSV_HEADER = "timestamp,arbitration_id,extended,remote,error,dlc,data"
#: A candump -L line: ``(1767225600.000000) can0 100#0011223344556677``.
_CANDUMP_LINE = re.compile(r"^\(\s*\d+(\.\d*)?\)\s+\S+\s+[0-9A-Fa-f]{1,8}#")


def suffix_of(path: str | os.PathLike[str]) -> str:
    """The CAN log suffix of ``path`` (``.can.csv`` counts as ``.csv``)."""
    return Path(path).suffix.lower()


def _text_format(text: str) -> str | None:
    """The suffix of a text CAN log from its first characters (python-can CSV, ASC, candump), or None."""
    stripped = text.lstrip()
    first = stripped.split("\n", 1)[0].strip()
    if stripped.startswith(_CSV_HEADER):
        return ".csv"
    if first.startswith("date ") and ("base hex" in text[:400] or "base dec" in text[:400]):
        return ".asc"
    if _CANDUMP_LINE.match(first):
        return ".log"
    return None


def sniff_bytes(head: bytes) -> bool:
    """A BLF file, a python-can CSV log, an ASC log or a candump log."""
    return head.startswith(b"LOGG") or _text_format(head.decode("utf-8-sig", errors="replace")) is not None


def _messages(path: Path) -> tuple[Frames, dict[str, Any]]:
    """Every frame in the log (as arrays), and what the file said about its time base."""
    import can

    info: dict[str, Any] = {"log_format": suffix_of(path).lstrip("."), "absolute_time": True, "truncated_last_line": False}
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
            fh.seek(0, os.SEEK_END)
            if fh.tell():
                fh.seek(-1, os.SEEK_END)
            last = fh.read(1)
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=path) from None
    if head.startswith(b"LOGG"):
        info["log_format"] = "blf"
        reader = can.BLFReader(str(path))
        # the header is only completed when the writer stops, and holds calendar times after 1990 only
        info["absolute_time"] = reader.object_count > 0 and reader.start_timestamp > 0
        return _frames_of(list(reader)), info
    if last == b"\n" and _text_format(head.removeprefix(b"\xef\xbb\xbf").decode("utf-8", errors="replace")) == ".csv":
        frames = _csv_frames(path)  # streamed from the file, a block at a time
        if frames is not None:
            info["log_format"] = "csv"
            return frames, info
    raw = path.read_bytes()
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    if raw and not raw.endswith(b"\n"):
        info["truncated_last_line"] = raw.count(b"\n") + 1
        raw = raw[: raw.rfind(b"\n") + 1]
    fmt = _text_format(raw[:4096].decode("utf-8", errors="replace"))  # the format from its first lines
    if fmt is None:
        raise ImubenchError("expected a CAN log (BLF, ASC, python-can CSV or candump log)", source=path)
    info["log_format"] = fmt.lstrip(".")
    if fmt == ".csv" and info["truncated_last_line"]:
        frames = _csv_frames(raw)
        if frames is not None:
            return frames, info
    text = raw.decode("utf-8", errors="strict")
    kwargs = {"relative_timestamp": False} if fmt == ".asc" else {}
    if fmt == ".asc":
        text = _pad_asc_milliseconds(text)
    try:
        return _frames_of(list(_can_class(_READERS[fmt])(_io.StringIO(text), **kwargs))), info
    except Exception as err:  # python-can's text parsers raise many kinds; name the line it stopped at
        name = {".csv": "python-can CSV", ".asc": "ASC", ".log": "candump"}[fmt]
        raise ImubenchError(f"read as a {name} CAN log (by its first line), but python-can cannot parse it: {type(err).__name__}: {err}",
                            source=path, line=_first_bad_line(_can_class(_READERS[fmt]), text, kwargs)) from None


def _frames_of(messages: list[can.Message]) -> Frames:
    """python-can messages as :class:`~imubench.io.wb3_frames.Frames` (the payload's own length as dlc)."""
    from imubench.io.wb3_frames import Frames

    n = len(messages)
    data = np.zeros((n, 8), dtype=np.uint8)
    dlc = np.empty(n, dtype=np.int64)
    for k, m in enumerate(messages):
        payload = bytes(m.data)[:8]
        dlc[k] = len(m.data)
        data[k, : len(payload)] = np.frombuffer(payload, dtype=np.uint8)
    return Frames(np.array([m.timestamp for m in messages], dtype=float), np.array([m.arbitration_id for m in messages], dtype=np.int64),
                  data, dlc, np.array([m.is_extended_id for m in messages], dtype=bool),
                  np.array([m.is_error_frame for m in messages], dtype=bool), np.array([m.is_remote_frame for m in messages], dtype=bool))


_HEX_ID = re.compile(r"0x[0-9a-f]+")
_B64_OK = np.zeros(256, dtype=bool)
_B64_OK[np.frombuffer(b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/=", dtype=np.uint8)] = True


def _by_length(offsets: NDArray[np.int64], chars: NDArray[np.uint8]) -> Iterator[tuple[NDArray[np.intp], NDArray[np.uint8]]]:
    """The rows of a string column grouped by length: each group's row indices and characters (rows, length)."""
    lengths = np.diff(offsets)
    for length in np.flatnonzero(np.bincount(lengths)).tolist():
        rows = np.flatnonzero(lengths == length)
        if length == 0:
            yield rows, np.zeros((len(rows), 0), dtype=np.uint8)
            continue
        inside = np.repeat(lengths == length, lengths)
        yield rows, chars[offsets[0] : offsets[-1]][inside].reshape(len(rows), length)


def _csv_frames(source: bytes | Path) -> Frames | None:
    """A python-can CSV log (a file, or its bytes) parsed in blocks (pyarrow's CSV reader, base64 with numpy): the
    frames python-can's reader gives (a test holds the two equal), for a log in the form its writer writes; None for
    anything else (damaged lines, other spellings, text that is not ASCII), which python-can's own reader then reads
    or names."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    names = _CSV_HEADER.split(",")
    if isinstance(source, bytes):
        stream = pa.py_buffer(source)
    else:
        stream = pa.input_stream(str(source))
    from imubench.io.wb3_frames import Frames

    # the rows after the header (a log whose last line has no line end has one more, which ends the block loop
    # with None: python-can's reader then reads it)
    rows = max((source.count(b"\n") if isinstance(source, bytes) else count_newlines(source)) - 1, 0)
    columns: list[NDArray] = []  # the frames' arrays, made for every row at the first block and filled block by block
    filled = 0
    try:  # in blocks of rows: a long log's text columns never exist all at once
        reader = pcsv.open_csv(stream, read_options=pcsv.ReadOptions(column_names=names, skip_rows=1, block_size=CSV_BLOCK_BYTES, use_threads=False),
                               parse_options=pcsv.ParseOptions(quote_char=False, escape_char=False, newlines_in_values=False,
                                                               ignore_empty_lines=False),
                               convert_options=pcsv.ConvertOptions(column_types={"timestamp": pa.float64(), "dlc": pa.int64(),
                                                                                 **{c: pa.string() for c in names[1:] if c != "dlc"}},
                                                                   strings_can_be_null=False, quoted_strings_can_be_null=False))
        for batch in reader:
            part = _batch_frames(batch)
            if part is None or filled + len(part) > rows:
                return None
            values = [getattr(part, f.name) for f in dataclasses.fields(Frames)]
            if not columns:
                columns = [np.empty((rows, *v.shape[1:]), dtype=v.dtype) for v in values]
            for column, v in zip(columns, values):
                column[filled : filled + len(part)] = v
            filled += len(part)
    except (pa.ArrowInvalid, UnicodeEncodeError, ValueError, OSError):
        return None
    finally:
        pa.default_memory_pool().release_unused()  # the parser's blocks, which its allocator would keep
    if not filled:
        return None
    return Frames(*(c[:filled] for c in columns))


#: The CSV reader's block: rows are parsed and converted this many bytes at a time.
CSV_BLOCK_BYTES = 8 << 20


def _batch_frames(table: Any) -> Frames | None:
    """One block of a python-can CSV log (a pyarrow record batch) as frames; None if any row is not as python-can writes it."""
    n = table.num_rows
    stamps, stamp_null = arrow_values(table.column("timestamp"), np.float64, n)
    dlc_col, dlc_null = arrow_values(table.column("dlc"), np.int64, n)
    if n == 0 or stamp_null is not None or dlc_null is not None or not np.isfinite(stamps).all():
        return None  # an empty (or "NaN", "null") timestamp or length: python-can's reader decides, and names the line it cannot read
    flags = {}
    for c in ("extended", "remote", "error"):
        offsets, chars = _arrow_strings(table.column(c), n)
        if (np.diff(offsets) != 1).any():
            return None
        v = chars[offsets[:-1]]
        if not ((v == ord("0")) | (v == ord("1"))).all():
            return None
        flags[c] = v == ord("1")
    offsets, chars = _arrow_strings(table.column("arbitration_id"), n)
    ids = np.zeros(n, dtype=np.int32)
    for rows, text in _by_length(offsets, chars):  # "0x" and lowercase hex digits, as hex() writes them
        if not 3 <= text.shape[1] <= 8:
            return None
        keys = np.zeros((len(rows), 8), dtype=np.uint8)
        keys[:, : text.shape[1]] = text
        key = keys.view("<u8").ravel()
        values = np.zeros(len(rows), dtype=np.int32)
        for u in np.unique(key).tolist():  # a log holds a handful of identifiers
            spelled = int(u).to_bytes(8, "little").rstrip(b"\0").decode("ascii", "replace")
            if not _HEX_ID.fullmatch(spelled):
                return None
            values[key == u] = int(spelled, 16)
        ids[rows] = values
    offsets, chars = _arrow_strings(table.column("data"), n)
    data = np.zeros((n, 8), dtype=np.uint8)
    dlc = np.zeros(n, dtype=np.int8)
    for rows, text in _by_length(offsets, chars):  # base64, as b64encode writes it: each row's padding at its end
        length = text.shape[1]
        if length == 0:  # no payload (a frame of length 0, a remote or an error frame): its data stay zero
            continue
        if length % 4 or length > 12 or not _B64_OK[text].all():
            return None
        pad = (text == ord("=")).sum(axis=1)
        if (pad > 2).any() or (text[:, : length - 2] == ord("=")).any() or ((text[:, length - 2] == ord("=")) & (text[:, length - 1] != ord("="))).any():
            return None
        decoded = np.frombuffer(binascii.a2b_base64(np.where(text == ord("="), ord("A"), text).tobytes()), dtype=np.uint8)
        decoded = decoded.reshape(len(rows), length // 4 * 3)
        n_bytes = decoded.shape[1] - pad
        width = min(8, decoded.shape[1])
        if (n_bytes > 8).any():
            return None
        data[rows, :width] = decoded[:, :width] * (np.arange(width)[None, :] < n_bytes[:, None])
        dlc[rows] = n_bytes
    if (dlc_col != dlc).any():
        return None  # a dlc column that disagrees with its payload: python-can's reader decides what it means
    from imubench.io.wb3_frames import Frames

    return Frames(stamps, ids, data, dlc, flags["extended"], flags["error"], flags["remote"])


def _arrow_strings(column: Any, n: int) -> tuple[NDArray[np.int64], NDArray[np.uint8]]:
    """A string pyarrow column (no nulls) as its offsets (n + 1) and its characters, from its buffers."""
    arr = column.combine_chunks() if hasattr(column, "combine_chunks") else column
    _, offset_buffer, char_buffer = arr.buffers()
    offsets = np.frombuffer(offset_buffer, dtype=np.int32)[arr.offset : arr.offset + n + 1].astype(np.int64)
    chars = np.frombuffer(char_buffer, dtype=np.uint8) if char_buffer is not None else np.zeros(0, np.uint8)
    return offsets, chars


def _first_bad_line(reader: type, text: str, kwargs: dict[str, Any]) -> int | None:
    """The 1-based line at which ``reader`` first fails on ``text`` (its parsers stream: every longer
    prefix fails too), by bisection over prefixes; None if no prefix fails alone."""
    lines = text.splitlines(keepends=True)

    def fails(k: int) -> bool:
        try:
            list(reader(_io.StringIO("".join(lines[:k])), **kwargs))
        except Exception:  # noqa: BLE001 - any parser error is what is searched for
            return True
        return False

    if not fails(len(lines)):
        return None
    lo, hi = 0, len(lines)  # fails(hi) holds, fails(lo) does not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if fails(mid) else (mid, hi)
    return hi


def read(path: str | os.PathLike[str]) -> Recording:
    """The WB-3 streams of a CAN log: ``imu`` and, if the log has attitude frames, ``attitude``."""
    from imubench.io import wb3_frames
    from imubench.io import wb3_protocol as protocol

    p = Path(path)
    try:
        frames, info = _messages(p)
    except ImubenchError:
        raise
    except Exception as err:  # python-can's parsers (and a damaged file's decoding) raise many kinds
        raise ImubenchError(f"not a readable CAN log: {type(err).__name__}: {err}", source=p) from None
    bulk = wb3_frames.decode_bulk(frames)
    n_frames = len(frames)
    if bulk is not None:  # a regular log: decoded with arrays
        arrays, stats = bulk
        samples_found = len(arrays["t_s"])
        del frames
    else:  # gaps, damaged or foreign frames: the streaming decoder, frame by frame
        samples, stats = wb3_frames.decode_stream(frames)
        samples_found = len(samples)
        arrays = protocol.samples_to_arrays(samples) if len(samples) >= 2 else None
    info["decoded"] = "bulk" if bulk is not None else "frame by frame"
    if samples_found < 2 or arrays is None:
        raise ImubenchError(
            f"expected WB-3 frames (identifiers 0x100-0x103, 0x110 of the WB-3 DBC), found {samples_found} complete"
            f" samples in {n_frames} frames",
            source=p,
        )
    imu, attitude = protocol.to_series(arrays, source=str(p), stats=stats)
    info.update(stats.as_dict())
    streams: dict[str, Any] = {STREAM: imu}
    if attitude is not None:
        streams[ATTITUDE_STREAM] = attitude
    meta: dict[str, Any] = {"wb3_can": info}
    if info["truncated_last_line"]:
        meta["findings"] = [cut_short(info["truncated_last_line"])]
    return Recording(streams, metadata=meta, source=str(p))


def open_writer(path: str | os.PathLike[str], *, overwrite: bool = False, line_buffered: bool = False, **options: Any) -> Any:
    """A python-can writer for a new log at ``path`` (by suffix: .blf, .asc, .csv, .log).

    The file is created exclusively unless ``overwrite``. ``line_buffered`` opens text logs
    line-buffered and BLF logs unbuffered with small containers, so a killed process loses at
    most the frame being written (text) or one 4 KiB container (BLF).
    """
    p = Path(path)
    suffix = suffix_of(p)
    if suffix not in WRITERS:
        raise ImubenchError(f"cannot write a CAN log named {p.name}: expected a suffix in {sorted(WRITERS)}", source=p)
    name, binary = WRITERS[suffix]
    cls = _can_class(name)
    mode = ("w" if overwrite else "x") + ("b" if binary else "")
    try:
        if binary:
            fh = open(p, mode, buffering=0 if line_buffered else -1)
        else:
            fh = open(p, mode, buffering=1 if line_buffered else -1, encoding="ascii", newline="\n")
    except FileExistsError:
        raise ImubenchError("the file exists; refusing to overwrite it", option="overwrite", source=p) from None
    except OSError as err:
        raise ImubenchError(f"cannot create the file: {err.strerror or err}", source=p) from None
    if binary and line_buffered:
        options.setdefault("max_container_size", 4096)
    return cls(fh, **options)


def write(
    series: ImuSeries,
    path: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    attitude: AttitudeSeries | None = None,
    quantise: bool = False,
    first_counter: int = 0,
    bitrate: int = BITRATE,
) -> None:
    """Write ``series`` (and the on-board ``attitude`` on the same timestamps) as the WB-3 sends it.

    Sample k's frames are stamped ``series.t_s[k]`` plus their time on the wire at
    ``bitrate``. Values must be whole counts of the WB-3's ADCs (as the virtual lab's are)
    unless ``quantise``; values outside its range are an error.
    """
    import can

    from imubench.io import wb3_frames
    from imubench.io import wb3_protocol as protocol

    counts = protocol.series_to_counts(series, quantise=quantise)
    quat = None
    if attitude is not None:
        if len(attitude) != len(series) or (attitude.t_s != series.t_s).any():
            raise ImubenchError("the on-board attitude must have the IMU stream's timestamps", source=path)
        quat = protocol.quat_to_fields(attitude.q_wxyz)
    if suffix_of(path) == ".blf" and series.t_s[0] < BLF_MIN_TIME_S:
        raise ImubenchError(
            f"BLF keeps absolute times only after 1990 (Unix time {BLF_MIN_TIME_S:.0f} s); these start at"
            f" {series.t_s[0]:.6g} s and would come back shifted: write a .can.csv log instead",
            source=path,
        )
    # each frame is stamped with its sample's time plus the wire time of the frames before it, added one by one
    wire = np.zeros(max(m.frame_id for m in protocol.database().messages) + 1)
    for m in protocol.database().messages:
        wire[m.frame_id] = protocol.frame_bits(m.length) / bitrate

    def blocks() -> Iterator[tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.uint8], NDArray[np.int64]]]:
        """The frames, a block of samples at a time (blocks end where a status frame closes its samples)."""
        n = len(series)
        every = protocol.STATUS_EVERY
        edges = [0, *range((-first_counter) % every + WRITE_SAMPLES, n, WRITE_SAMPLES), n]
        for k0, k1 in zip(edges[:-1], edges[1:]):
            if k1 <= k0:
                continue
            part = {name: c[k0:k1] for name, c in counts.items()}
            q = None if quat is None else (quat[0][k0:k1], quat[1][k0:k1])
            sample, ids, data, dlc = wb3_frames.encode_bulk(part, q, first_counter=first_counter + k0)
            stamps = series.t_s[k0 + sample].astype(float)
            position = np.arange(len(sample)) - np.searchsorted(sample, sample)  # the frame's place within its sample
            for p in range(1, int(position.max()) + 1 if len(position) else 1):
                at = np.flatnonzero(position == p)
                stamps[at] = stamps[at - 1] + wire[ids[at - 1]]
            yield stamps, ids, data, dlc

    if suffix_of(path) == ".csv" and WRITERS[".csv"][0] == "CSVWriter":
        _write_csv_log(path, blocks(), overwrite=overwrite)
        return
    writer = open_writer(path, overwrite=overwrite)
    write_frame, message = writer.on_message_received, can.Message
    try:
        for stamps, ids, data, dlc in blocks():
            payload = data.tobytes()
            for k, (t, frame_id, n) in enumerate(zip(stamps.tolist(), ids.tolist(), dlc.tolist())):
                write_frame(message(timestamp=t, arbitration_id=frame_id, data=payload[8 * k : 8 * k + n], is_extended_id=False))
    finally:
        writer.stop()


#: Samples encoded and written at a time (with their four or five frames each).
WRITE_SAMPLES = 16000


def _write_csv_log(path: str | os.PathLike[str], blocks: Iterable[tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.uint8], NDArray[np.int64]]],
                   *, overwrite: bool = False) -> None:
    """The python-can CSV log python-can's ``CSVWriter`` writes for these standard data frames (blocks of
    stamps, identifiers, payloads and lengths), byte for byte (a test holds the two equal), formatted a
    block at a time with whole columns at once."""
    from imubench.io.files import new_text_file
    from imubench.io.table_writer import append_rows

    with new_text_file(path, overwrite=overwrite) as fh:
        fh.write(_CSV_HEADER + "\n")
        for stamps, ids, data, dlc in blocks:
            n = len(stamps)
            hexes = np.empty(n, dtype=object)
            for frame_id in np.unique(ids).tolist():
                hexes[ids == frame_id] = hex(frame_id)
            lengths = np.empty(n, dtype=object)
            encoded = np.empty(n, dtype=object)
            for length in np.unique(dlc).tolist():
                rows = np.flatnonzero(dlc == length)
                lengths[rows] = str(length)
                padded = -(-length // 3) * 3
                block = np.zeros((len(rows), padded), dtype=np.uint8)
                block[:, :length] = data[rows, :length]
                chars = np.frombuffer(binascii.b2a_base64(block.tobytes(), newline=False), dtype=np.uint8).reshape(len(rows), padded // 3 * 4).copy()
                if padded - length:
                    chars[:, chars.shape[1] - (padded - length) :] = ord("=")
                encoded[rows] = chars.view(f"S{chars.shape[1]}").ravel().astype(str) if len(rows) else []
            flag = ["0"] * n  # standard data frames: not extended, not remote, not error
            append_rows(fh, [stamps, hexes.tolist(), flag, flag, flag, lengths.tolist(), encoded.tolist()])


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=False,
                detect=by_head(sniff_bytes),
                write=write,
                series_type=ImuSeries,
                suffixes=(".blf", ".asc", ".can.csv", ".log"),
                describes="a WB-3 CAN log")
