"""WB-3 CAN logs: any log python-can reads (BLF, ASC, python-can CSV, candump .log, ...),
decoded with the WB-3 DBC (:mod:`imubench.hwdrivers.wb3.protocol`).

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

import functools
import io as _io
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, Recording
from imubench.io._text import cut_short

if TYPE_CHECKING:
    import can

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
#: the WB-3's bit rate (:data:`imubench.hwdrivers.wb3.protocol.BITRATE`; a test holds the two equal)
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


def _messages(path: Path) -> tuple[list[can.Message], dict[str, Any]]:
    """Every message in the log, and what the file said about its time base."""
    import can

    info: dict[str, Any] = {"log_format": suffix_of(path).lstrip("."), "absolute_time": True, "truncated_last_line": False}
    try:
        with open(path, "rb") as fh:
            head = fh.read(64)
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=path) from None
    if head.startswith(b"LOGG"):
        info["log_format"] = "blf"
        reader = can.BLFReader(str(path))
        # the header is only completed when the writer stops, and holds calendar times after 1990 only
        info["absolute_time"] = reader.object_count > 0 and reader.start_timestamp > 0
        return list(reader), info
    raw = path.read_bytes()
    text = raw.decode("utf-8-sig", errors="strict")
    if text and not text.endswith("\n"):
        info["truncated_last_line"] = text.count("\n") + 1
        text = text[: text.rfind("\n") + 1]
    fmt = _text_format(text)
    if fmt is None:
        raise ImubenchError("expected a CAN log (BLF, ASC, python-can CSV or candump log)", source=path)
    info["log_format"] = fmt.lstrip(".")
    kwargs = {"relative_timestamp": False} if fmt == ".asc" else {}
    if fmt == ".asc":
        text = _pad_asc_milliseconds(text)
    try:
        return list(_can_class(_READERS[fmt])(_io.StringIO(text), **kwargs)), info
    except Exception as err:  # python-can's text parsers raise many kinds; name the line it stopped at
        name = {".csv": "python-can CSV", ".asc": "ASC", ".log": "candump"}[fmt]
        raise ImubenchError(f"read as a {name} CAN log (by its first line), but python-can cannot parse it: {type(err).__name__}: {err}",
                            source=path, line=_first_bad_line(_can_class(_READERS[fmt]), text, kwargs)) from None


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
    from imubench.hwdrivers.wb3 import protocol

    p = Path(path)
    try:
        messages, info = _messages(p)
    except ImubenchError:
        raise
    except Exception as err:  # python-can's parsers (and a damaged file's decoding) raise many kinds
        raise ImubenchError(f"not a readable CAN log: {type(err).__name__}: {err}", source=p) from None
    decoder = protocol.Decoder()
    samples = []
    for m in messages:
        s = decoder.feed(m.timestamp, m.arbitration_id, bytes(m.data), is_extended_id=m.is_extended_id,
                         is_error_frame=m.is_error_frame, is_remote_frame=m.is_remote_frame)
        if s is not None:
            samples.append(s)
    last = decoder.flush()
    if last is not None:
        samples.append(last)
    if len(samples) < 2:
        raise ImubenchError(
            f"expected WB-3 frames (identifiers 0x100-0x103, 0x110 of the WB-3 DBC), found {len(samples)} complete"
            f" samples in {len(messages)} frames",
            source=p,
        )
    arrays = protocol.samples_to_arrays(samples)
    imu, attitude = protocol.to_series(arrays, source=str(p), stats=decoder.stats)
    info.update(decoder.stats.as_dict())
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
        raise ImubenchError("the file exists; refusing to overwrite it (pass --force)", source=p) from None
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

    from imubench.hwdrivers.wb3 import protocol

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
    writer = open_writer(path, overwrite=overwrite)
    db = protocol.database()
    wire_s = {m.frame_id: protocol.frame_bits(m.length) / bitrate for m in db.messages}
    write_frame, message = writer.on_message_received, can.Message
    try:
        for t, frames in zip(series.t_s.tolist(), protocol.encode_samples(counts, quat, first_counter=first_counter)):
            for arbitration_id, data in frames:
                write_frame(message(timestamp=t, arbitration_id=arbitration_id, data=data, is_extended_id=False))
                t += wire_s[arbitration_id]
    finally:
        writer.stop()
