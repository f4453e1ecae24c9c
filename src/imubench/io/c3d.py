"""C3D motion-capture files (marker points), through ezc3d.

Points are read with their ``POINT:LABELS``, ``POINT:RATE`` and ``POINT:UNITS``
(mm, cm or m, converted to metres); a point with a negative residual, which ezc3d
returns as NaN, is a gap. Timestamps are ``(first_frame + k) / rate`` seconds, with
ezc3d's 0-based ``first_frame``. Before ezc3d sees a file its header and parameter block
are checked here, and ezc3d (C++) runs in a child process: on a damaged file it can crash
or hang, which must give a clear error, never take imubench down.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import MarkerSeries, Recording
from imubench.io.files import new_path
from imubench.io.format import Format
from imubench.io.vicon_csv import UNITS_M, frame_numbers, infer_rate

NAME = "c3d"
STREAM = "markers"
BLOCK = 512
#: Enough of the file for the header block and the parameter section header (block <= 255).
HEAD_BYTES = 256 * BLOCK
#: The child reader's time limit: seconds, plus one per 10 MB (ezc3d reads ~100 MB/s here).
READER_TIMEOUT_S = 10
PROCESSORS = {84: "<", 85: "<", 86: ">"}  # Intel, DEC (little-endian words), MIPS (big-endian)


def sniff_bytes(head: bytes) -> bool:
    return len(head) >= 2 and head[1] == 0x50


def _check_header(p: Path, raw: bytes, size: int) -> None:
    """Check the header block and the parameter section's first bytes.

    ``raw`` is the start of the file (at least up to the parameter section's header, which
    the first byte places within the first 255 blocks) and ``size`` its length in bytes.
    """
    if size < 2 * BLOCK or raw[1] != 0x50:
        raise ImubenchError("expected a C3D file (byte 2 = 0x50 and at least two 512-byte blocks)", source=p)
    param_start = (raw[0] - 1) * BLOCK
    if raw[0] < 2 or param_start + 4 > size:
        raise ImubenchError(f"the C3D parameter section (block {raw[0]}) lies outside the file", source=p)
    proc = raw[param_start + 3]
    if proc not in PROCESSORS:
        raise ImubenchError(f"unknown C3D processor type {proc}: expected 84 (Intel), 85 (DEC) or 86 (MIPS)", source=p)
    e = PROCESSORS[proc]
    n_points, n_analog, first, last = struct.unpack_from(e + "4H", raw, 2)
    data_start = struct.unpack_from(e + "H", raw, 16)[0]
    if proc == 85:
        scale_negative = bool(raw[13] & 0x80)  # DEC float: sign in bit 15 of its first little-endian word
    else:
        scale_negative = struct.unpack_from(e + "f", raw, 12)[0] < 0
    n_param_blocks = raw[param_start + 2]
    if data_start < 2 or (data_start - 1) * BLOCK > size or param_start + n_param_blocks * BLOCK > size:
        raise ImubenchError("the C3D header points outside the file (truncated file?)", source=p)
    if last < first:
        raise ImubenchError(f"the C3D header has last frame {last} before first frame {first}", source=p)
    frames = last - first + 1
    word = 4 if scale_negative else 2
    needed = (data_start - 1) * BLOCK + frames * (4 * n_points + n_analog) * word
    if needed > size:
        raise ImubenchError(
            f"the C3D file is truncated: {frames} frames of {n_points} points need {needed} bytes, the file has {size}",
            source=p,
        )


def _run_reader(p: Path, size: int) -> dict[str, np.ndarray]:
    """ezc3d's view of the file, read in a child process (see ``_c3d_child.py``)."""
    limit = READER_TIMEOUT_S + size / 10e6
    with tempfile.TemporaryDirectory(prefix="imubench-c3d-") as tmp:
        out = Path(tmp) / "points.npz"
        try:
            proc = subprocess.run(
                [sys.executable, str(Path(__file__).with_name("_c3d_child.py")), str(p), str(out)],
                capture_output=True,
                text=True,
                timeout=limit,
            )
        except subprocess.TimeoutExpired:
            raise ImubenchError(f"the C3D reader did not finish within {limit:.0f} s: the file is damaged", source=p) from None
        if proc.returncode != 0 or not out.exists():
            why = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"the reader crashed (exit {proc.returncode})"
            raise ImubenchError(f"not a readable C3D file: {why}", source=p)
        with np.load(out) as npz:
            return {k: npz[k] for k in npz.files}


def read(path: str | os.PathLike[str]) -> Recording:
    """One ``MarkerSeries`` stream named ``markers`` (metres, mocap world frame)."""
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            head = fh.read(HEAD_BYTES)  # the child reads the data; only the header is needed here
            size = os.fstat(fh.fileno()).st_size
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=p) from None
    _check_header(p, head, size)
    c = _run_reader(p, size)
    points = c["points"]
    labels = [s.strip() for s in c["labels"].tolist()]
    units = c["units"][0].strip() if len(c["units"]) else "mm"
    if units not in UNITS_M:
        raise ImubenchError(f"POINT:UNITS is {units!r}: expected one of {sorted(UNITS_M)}", source=p)
    if points.ndim != 3 or points.shape[0] != 4 or len(labels) < points.shape[1] or not len(c["rate"]):
        raise ImubenchError(f"expected points of shape (4, labels, frames), got {points.shape} for {len(labels)} labels", source=p)
    rate = float(c["rate"][0])
    if not rate > 0:
        raise ImubenchError(f"expected a positive POINT:RATE, got {rate}", source=p)
    first = int(c["first_frame"])
    pos = np.transpose(points[:3], (2, 1, 0)) * UNITS_M[units]
    t = (first + np.arange(pos.shape[0])) / rate
    series = MarkerSeries(t, pos, tuple(labels[: points.shape[1]]), frame="mocap_world", source=str(p), clock="mocap")
    return Recording({STREAM: series}, metadata={"rate_hz": rate, "first_frame": first}, source=str(p))


def write(series: MarkerSeries, path: str | os.PathLike[str], *, rate_hz: float | None = None, overwrite: bool = False) -> None:
    """Write ``series`` as C3D points in mm (float storage; gaps as invalid points).

    The samples must lie on a regular grid that starts at t = 0 (C3D frames are numbered
    from the start of the capture).
    """
    import ezc3d

    rate = rate_hz or round(infer_rate(series.t_s, series.source), 6)
    frames = frame_numbers(series.t_s, rate, series.source) - 1
    if frames[0] != 0 or np.any(np.diff(frames) != 1):
        raise ImubenchError("C3D needs consecutive frames from t = 0 (write gaps as NaN positions)", source=series.source)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(series.names)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    pts = np.ones((4, len(series.names), len(series)))
    pts[:3] = np.transpose(series.positions_m, (2, 1, 0)) * 1e3
    c["data"]["points"] = pts
    with new_path(path, overwrite=overwrite) as tmp:
        c.write(str(tmp))


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=False,
                detect=lambda probe: not probe.is_dir and (probe.path.suffix.lower() == ".c3d" or (sniff_bytes(probe.head) and b"\x00" in probe.head)),
                write=write,
                series_type=MarkerSeries,
                suffixes=(".c3d",),
                describes="a C3D file")
