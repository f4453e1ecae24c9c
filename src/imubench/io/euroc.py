"""EuRoC / ASL dataset folders: ``mav0/imu0/data.csv`` and the motion-capture or ground-truth poses.

A folder ``DIR`` holding ``mav0/`` (or ``mav0`` itself) is read as one recording with a stream
per sensor folder found:

* ``imu0``: ``#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z [m s^-2]`` -> an :class:`ImuSeries`
  in frame ``imu0`` (no magnetometer);
* ``vicon0``, ``mocap0``, ``leica0`` or ``state_groundtruth_estimate0``:
  ``#timestamp [ns], p_RS_R_x [m], ..., q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []`` -> an
  :class:`AttitudeSeries` ``q_R_S`` (frames ``R`` -> ``<name>_world``, ``S`` -> ``<name>_body``).

Timestamps are integer nanoseconds on the dataset's clock, read as seconds.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, Recording
from imubench.io.format import Format
from imubench.io.tables import at_lines, parse_number, read_text_lines

NAME = "euroc"
POSE_FOLDERS = ("vicon0", "mocap0", "leica0", "state_groundtruth_estimate0")


def root_of(path: str | os.PathLike[str]) -> Path | None:
    """The ``mav0`` folder of a EuRoC/ASL dataset at ``path`` (the dataset folder or ``mav0``), or None."""
    p = Path(path)
    for mav in (p / "mav0", p):
        if mav.is_dir() and ((mav / "imu0" / "data.csv").is_file() or any((mav / f / "data.csv").is_file() for f in POSE_FOLDERS)):
            return mav
    return None


def _csv(path: Path, columns: int) -> tuple[np.ndarray, np.ndarray, list[dict[str, str]]]:
    """A sensor folder's ``data.csv``: its rows' first ``columns`` numbers, their line numbers, and what was found wrong
    with the file itself (a last line cut short: not read, and said)."""
    findings: list[dict[str, str]] = []
    lines = read_text_lines(path, findings)
    rows, row_lines = [], []
    for i, text in enumerate(lines):
        body = text.strip()
        if not body or body.startswith("#"):
            continue
        cells = body.split(",")
        if len(cells) < columns:
            raise ImubenchError(f"expected at least {columns} comma-separated values, got {len(cells)}", source=path, line=i + 1)
        rows.append([parse_number(c, path=path, line=i + 1, column=str(j)) for j, c in enumerate(cells[:columns])])
        row_lines.append(i + 1)
    if not rows:
        raise ImubenchError("expected data rows after the # header", source=path)
    return np.array(rows), np.array(row_lines), findings


def read(path: str | os.PathLike[str]) -> Recording:
    """The streams ``imu0`` and the pose folders found (see the module)."""
    mav = root_of(path)
    if mav is None:
        raise ImubenchError("not a EuRoC/ASL folder: expected mav0/imu0/data.csv or a pose folder (vicon0, ...)", source=path)
    streams: dict = {}
    findings: list[dict[str, object]] = []
    imu_csv = mav / "imu0" / "data.csv"
    if imu_csv.is_file():
        data, lines, found = _csv(imu_csv, 7)
        findings += [{**f, "streams": ["imu0"]} for f in found]
        with at_lines(imu_csv, lines):
            streams["imu0"] = ImuSeries(data[:, 0] * 1e-9, data[:, 1:4], data[:, 4:7], None, frame="imu0", source=str(imu_csv), clock="euroc")
    for name in POSE_FOLDERS:
        pose_csv = mav / name / "data.csv"
        if pose_csv.is_file():
            data, lines, found = _csv(pose_csv, 8)
            findings += [{**f, "streams": [name]} for f in found]
            with at_lines(pose_csv, lines):
                streams[name] = AttitudeSeries(data[:, 0] * 1e-9, data[:, 4:8], parent=f"{name}_world", child=f"{name}_body",
                                               source=str(pose_csv), clock="euroc")
    return Recording(streams, metadata={"dataset": "euroc", **({"findings": findings} if findings else {})}, source=str(mav))


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=False,
                detect=lambda probe: probe.is_dir and root_of(probe.path) is not None,
                write=None,
                series_type=None,
                suffixes=(),
                describes="",
                folder_describes="a EuRoC/ASL dataset (with mav0/)")
