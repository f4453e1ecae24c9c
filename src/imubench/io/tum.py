"""TUM trajectory files (evo's default): ``timestamp tx ty tz qx qy qz qw``, one pose per line.

Whitespace-separated; ``#`` lines are comments, and ``# key: value`` comments before the first
pose may name the frames (``parent_frame``, ``child_frame``, ``clock``; defaults ``tum_world``,
``tum_body``, ``tum``). The quaternion is ``x, y, z, w`` as in the format, read as imubench's
``[w, x, y, z]`` ``q_parent_child``; positions are not read (imubench scores attitude).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, Recording, as_recorded_quaternions, as_recorded_stamps
from imubench.io.files import new_text_file
from imubench.io.format import Format, by_first_line
from imubench.io.tables import at_lines, parse_number, read_text_lines

NAME = "tum"
STREAM = "trajectory"
COLUMNS = ("timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw")


def sniff(first: str) -> bool:
    """Eight numbers separated by whitespace."""
    cells = first.split()
    if len(cells) != 8 or "," in first:
        return False
    try:
        [float(c) for c in cells]
    except ValueError:
        return False
    return True


def read(path: str | os.PathLike[str]) -> Recording:
    """One ``AttitudeSeries`` stream named ``trajectory``."""
    p = Path(path)
    findings: list[dict[str, str]] = []
    lines = read_text_lines(p, findings)
    meta: dict = {}
    rows, row_lines = [], []
    for i, text in enumerate(lines):
        body = text.strip()
        if not body:
            continue
        if body.startswith("#"):
            key, sep, value = body[1:].partition(":")
            if sep and not rows:
                meta[key.strip()] = value.strip()
            continue
        cells = body.split()
        if len(cells) != 8:
            raise ImubenchError(f"expected 8 values ({' '.join(COLUMNS)}), got {len(cells)}", source=p, line=i + 1)
        rows.append([parse_number(c, path=p, line=i + 1, column=COLUMNS[j]) for j, c in enumerate(cells)])
        row_lines.append(i + 1)
    if not rows:
        raise ImubenchError(f"expected lines of {' '.join(COLUMNS)}, the file has none", source=p)
    data = np.array(rows)
    keep, repeated = as_recorded_stamps(data[:, 0])  # a stamp given twice: the first line kept
    data, lines_kept = data[keep], np.array(row_lines)[keep]
    findings += repeated
    with at_lines(p, lines_kept):
        q, normed = as_recorded_quaternions(data[:, [7, 4, 5, 6]], str(p))
        findings += normed
        series = AttitudeSeries(data[:, 0], q, parent=meta.get("parent_frame", "tum_world"),
                                child=meta.get("child_frame", "tum_body"), source=str(p), clock=meta.get("clock", "tum"))
    if findings:
        meta["findings"] = findings
    return Recording({STREAM: series}, metadata=meta, source=str(p))


def write(series: AttitudeSeries, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``series`` as a TUM trajectory (positions zero), with its frames in comments."""
    q = series.q_wxyz
    with new_text_file(path, overwrite=overwrite) as fh:
        fh.write(f"# parent_frame: {series.parent}\n# child_frame: {series.child}\n# clock: {series.clock or 'tum'}\n")
        fh.write("# " + " ".join(COLUMNS) + "\n")
        for t, (w, x, y, z) in zip(series.t_s.tolist(), q.tolist()):
            fh.write(f"{t!r} 0 0 0 {x!r} {y!r} {z!r} {w!r}\n")


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=True,
                detect=by_first_line(sniff),
                write=write,
                series_type=AttitudeSeries,
                suffixes=(".tum", ".txt"),
                describes="a TUM trajectory (timestamp tx ty tz qx qy qz qw)")
