"""Vicon Nexus CSV export: the ``Trajectories`` section (marker positions).

What Nexus writes (other sections such as ``Devices`` or ``Model Outputs`` may come
before or after; they are skipped)::

    Trajectories
    100                                   <- frame rate, Hz
    ,,LFrame:V0,,,LFrame:V1,,,...         <- Subject:Marker names, one per X,Y,Z triple
    Frame,Sub Frame,X,Y,Z,X,Y,Z,...
    ,,mm,mm,mm,mm,mm,mm,...               <- units (mm, cm or m)
    1,0,512.3,88.1,1002.7,,,,...          <- empty cells: marker not seen in that frame
    (blank line ends the section)

Some locales export with ``;`` between cells and ``,`` as decimal mark; both are read.
Timestamps are ``(Frame - 1) / rate`` seconds on the Vicon clock (frame 1 is t = 0, and
the frame numbers of a trimmed export are kept). Marker names drop the subject prefix
unless two subjects share a marker name.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import MarkerSeries, Recording
from imubench.io.files import new_text_file
from imubench.io.format import Format, by_first_line
from imubench.io.tables import at_lines, numeric_rows, parse_number, read_text_lines

NAME = "vicon-csv"
SECTION = "Trajectories"
KNOWN_SECTIONS = ("Trajectories", "Devices", "Model Outputs", "Joints", "Segments")
UNITS_M = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
STREAM = "markers"


def sniff(first_line: str) -> bool:
    return first_line.strip().strip(",;") in KNOWN_SECTIONS


#: Frame rates a capture system may declare, Hz.
MIN_RATE_HZ, MAX_RATE_HZ = 1.0, 100_000.0
#: No marker of a capture volume is farther than this from its origin, metres.
MAX_POSITION_M = 1000.0
#: A section longer than this many rows is parsed at once (pyarrow), shorter ones row by row.
FAST_ROWS = 2000
#: Rows formatted together when writing.
CHUNK_ROWS = 4096


def read(path: str | os.PathLike[str]) -> Recording:
    """One ``MarkerSeries`` stream named ``markers`` (metres, Vicon world frame)."""
    p = Path(path)
    findings: list[dict[str, str]] = []
    lines = read_text_lines(p, findings)
    start = next((i for i, t in enumerate(lines) if t.strip().strip(",;") == SECTION), None)
    if start is None:
        raise ImubenchError(f"expected a {SECTION!r} section (a line reading {SECTION})", source=p)
    if len(lines) < start + 6:
        raise ImubenchError(
            f"the {SECTION} section is truncated after its {len(lines) - start} line(s): expected rate, names, header and "
            "units lines and data", source=p, line=len(lines)
        )
    header_line = lines[start + 3]
    delim = ";" if header_line.startswith("Frame;") else ","
    decimal_comma = delim == ";"
    header = [c.strip() for c in header_line.split(delim)]
    n = len(header)
    if header[:2] != ["Frame", "Sub Frame"] or (n - 2) % 3 or n < 5 or header[2:] != ["X", "Y", "Z"] * ((n - 2) // 3):
        raise ImubenchError("expected the header Frame,Sub Frame,X,Y,Z,X,Y,Z,...", source=p, line=start + 4)
    m = (n - 2) // 3
    rate = parse_number(
        lines[start + 1].split(delim)[0], path=p, line=start + 2, column="frame rate", decimal_comma=decimal_comma
    )
    if not MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
        raise ImubenchError(f"expected a frame rate in Hz between {MIN_RATE_HZ:g} and {MAX_RATE_HZ:g}, got {rate:g}",
                            source=p, line=start + 2)
    name_cells = [c.strip() for c in lines[start + 2].split(delim)]
    if len(name_cells) < 2 + 3 * (m - 1) + 1:
        raise ImubenchError(f"expected {m} marker names (one per X,Y,Z triple)", source=p, line=start + 3)
    full = [name_cells[2 + 3 * k] for k in range(m)]
    if not all(full):
        raise ImubenchError(f"expected a Subject:Marker name above every X,Y,Z triple, got {full}", source=p, line=start + 3)
    short = [f.split(":", 1)[-1] for f in full]
    names = short if len(set(short)) == len(short) else full
    subjects = sorted({f.split(":", 1)[0] for f in full if ":" in f})
    unit_cells = [c.strip() for c in lines[start + 4].split(delim)][2:]
    if len(unit_cells) != 3 * m or len(set(unit_cells)) != 1 or unit_cells[0] not in UNITS_M:
        raise ImubenchError(f"expected one unit for every coordinate, one of {sorted(UNITS_M)}", source=p, line=start + 5)
    scale = UNITS_M[unit_cells[0]]
    frames: list[int] = []
    coords: list[list[float]] = []
    row_lines: list[int] = []
    end = next((i for i in range(start + 5, len(lines)) if not lines[i].strip(" ,;")), len(lines))
    after = next((i for i in range(end, len(lines)) if lines[i].strip(" ,;")), None)
    if after is not None and _data_row(lines[after], delim, n):  # Nexus ends a section with a blank line, then a title
        raise ImubenchError(f"a blank line inside the {SECTION} data: rows go on at line {after + 1} (an edited or joined file?); "
                            f"expected the section to end there, or remove the blank line", source=p, line=end + 1)
    block = numeric_rows(lines[start + 5 : end], n, empty_ok=[False, False] + [True] * (n - 2)) \
        if delim == "," and end - start - 5 > FAST_ROWS else None
    if block is not None and not ((block[:, 0] == np.round(block[:, 0])).all() and (block[:, 1] == 0).all()):
        block = None
    if block is not None:  # a long, well-formed section: parsed at once
        frames, coords, row_lines = block[:, 0].astype(np.int64).tolist(), block[:, 2:], list(range(start + 6, end + 1))
    for i in range(start + 5, len(lines) if block is None else start + 5):  # row by row: it names what is wrong
        text = lines[i]
        if not text.strip(" ,;"):
            break
        line = i + 1
        cells = text.split(delim)
        if len(cells) != n:
            raise ImubenchError(f"expected {n} cells as in the header, got {len(cells)}", source=p, line=line)
        frame = parse_number(cells[0], path=p, line=line, column="Frame")
        sub = parse_number(cells[1], path=p, line=line, column="Sub Frame")
        if frame != int(frame) or sub != 0:
            raise ImubenchError(
                f"expected an integer Frame and Sub Frame 0, got {cells[0].strip()},{cells[1].strip()}", source=p, line=line
            )
        row = []
        for j in range(2, n):
            cell = cells[j]
            col = f"{names[(j - 2) // 3]}.{header[j]}"
            row.append(np.nan if not cell.strip() else parse_number(cell, path=p, line=line, column=col, decimal_comma=decimal_comma))
        frames.append(int(frame))
        coords.append(row)
        row_lines.append(line)
    if not frames:
        raise ImubenchError(f"the {SECTION} section has no data rows", source=p, line=start + 6)
    pos = np.asarray(coords, dtype=float).reshape(len(frames), m, 3) * scale
    far = np.abs(pos) > MAX_POSITION_M
    if far.any():
        k, marker, axis = (int(v[0]) for v in np.nonzero(far))
        raise ImubenchError(f"{names[marker]}.{'XYZ'[axis]}: a coordinate {pos[k, marker, axis]:.6g} m from the origin; a capture "
                            f"volume is within {MAX_POSITION_M:g} m (a damaged file, or the wrong unit)", source=p, line=row_lines[k])
    t = (np.array(frames, dtype=float) - 1.0) / rate
    with at_lines(p, np.array(row_lines)):
        series = MarkerSeries(t, pos, tuple(names), frame="vicon_world", source=str(p), clock="vicon")
    meta: dict = {"rate_hz": rate, "subjects": subjects, "first_frame": frames[0]}
    if findings:
        meta["findings"] = findings
    return Recording({STREAM: series}, metadata=meta, source=str(p))


def _data_row(text: str, delim: str, n: int) -> bool:
    """Whether ``text`` looks like a row of the Trajectories data (n cells, an integer frame first)."""
    cells = text.split(delim)
    return len(cells) == n and cells[0].strip().isdigit()


def frame_numbers(t_s: np.ndarray, rate_hz: float, source: str) -> np.ndarray:
    """Frame numbers ``round(t * rate) + 1``; an error unless ``t_s`` lies on that grid."""
    k = t_s * rate_hz
    frames = np.round(k)
    off = np.abs(k - frames) > 1e-6
    if off.any():
        raise ImubenchError(
            f"a frame-based file needs samples on a regular {rate_hz:g} Hz grid; t = {t_s[off][0]!r} s is not",
            source=source,
            sample=int(np.argmax(off)),
        )
    return frames.astype(np.int64) + 1


def infer_rate(t_s: np.ndarray, source: str) -> float:
    """Frame rate (Hz) of a regularly sampled series: 1 / the smallest interval."""
    if len(t_s) < 2:
        raise ImubenchError("cannot infer a frame rate from fewer than 2 samples: pass rate_hz", source=source)
    return float(1.0 / np.min(np.diff(t_s)))


def write(
    series: MarkerSeries,
    path: str | os.PathLike[str],
    *,
    rate_hz: float | None = None,
    subject: str = "LFrame",
    overwrite: bool = False,
) -> None:
    """Write ``series`` as a Nexus Trajectories section in mm (gaps as empty cells)."""
    rate = rate_hz or round(infer_rate(series.t_s, series.source), 6)
    frames = frame_numbers(series.t_s, rate, series.source)
    mm = series.positions_m.reshape(len(series), -1) * 1e3
    with new_text_file(path, overwrite=overwrite) as fh:
        fh.write(f"{SECTION}\n{float(rate)!r}\n")
        fh.write(",," + ",".join(f"{subject}:{n},," for n in series.names).rstrip(",") + "\n")
        fh.write("Frame,Sub Frame" + ",X,Y,Z" * len(series.names) + "\n")
        fh.write(",," + ",".join(["mm"] * mm.shape[1]) + "\n")
        row_format = "%d,0," + ",".join(["%.6f"] * mm.shape[1]) + "\n"
        gap = np.isnan(mm).any(axis=1)
        for lo in range(0, len(mm), CHUNK_ROWS):  # whole rows formatted by one % each: the same text, in C
            hi = min(lo + CHUNK_ROWS, len(mm))
            if not gap[lo:hi].any():
                values = np.column_stack([frames[lo:hi], mm[lo:hi]]).tolist()
                fh.write((row_format * (hi - lo)) % tuple(v for row in values for v in row))
                continue
            for f, row in zip(frames[lo:hi], mm[lo:hi]):
                fh.write(f"{f},0," + ",".join("" if np.isnan(v) else f"{v:.6f}" for v in row) + "\n")
        fh.write("\n")


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=True,
                detect=by_first_line(sniff),
                write=write,
                series_type=MarkerSeries,
                suffixes=(".csv",),
                describes="a Vicon Nexus CSV export (Trajectories)")
