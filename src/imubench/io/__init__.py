"""File formats: one module per format, and a registry that picks the reader by content.

========================  ===============  ==================================================
format                    module           content
========================  ===============  ==================================================
``attitude-csv``          attitude_csv     ``t_s,qw,qx,qy,qz`` attitude (+ 0/1 mask columns)
``imu-csv``               imu_csv          raw IMU: gyro rad/s, specific force m/s^2, mag uT
``ic3-log``               ic3_log          InertiaCube3 host time + yaw, pitch, roll (deg)
``vicon-csv``             vicon_csv        Vicon Nexus CSV export, Trajectories section (mm)
``c3d``                   c3d              C3D marker points (ezc3d)
``broad-hdf5``            broad            BROAD trial: raw IMU + optical attitude
``wb3-can``               can_log          WB-3 CAN log (BLF, ASC, python-can CSV, candump) via its DBC
``ros-bag``               rosbag           ROS 1 bag file or ROS 2 bag folder: Imu, MagneticField, poses
``tum``                   tum              TUM trajectory ``timestamp tx ty tz qx qy qz qw`` (evo)
``euroc``                 euroc            EuRoC/ASL dataset folder: ``mav0/imu0``, ``vicon0``, ground truth
========================  ===============  ==================================================

:func:`read` returns a :class:`~imubench.core.series.Recording`; :func:`write` writes one
series in a format chosen by name or by the series type and the file suffix, and never
replaces an existing file unless asked.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries, Recording, Series
from imubench.io import attitude_csv, broad, c3d, can_log, euroc, ic3_log, imu_csv, rosbag, tum, vicon_csv
from imubench.io.files import describe_file, read_json, regular_file
from imubench.io.tables import first_content_line


@dataclass(frozen=True)
class Format:
    """A file format: how to recognise it, read it and (where it makes sense) write it."""

    name: str
    read: Callable[[str | os.PathLike[str]], Recording]
    text: bool
    sniff: Callable[[str], bool] | Callable[[bytes], bool]
    write: Callable[..., None] | None = None
    series_type: type | None = None
    suffixes: tuple[str, ...] = ()


FORMATS: dict[str, Format] = {
    f.name: f
    for f in (
        Format(attitude_csv.NAME, attitude_csv.read, True, attitude_csv.sniff, attitude_csv.write, AttitudeSeries, (".csv",)),
        Format(imu_csv.NAME, imu_csv.read, True, imu_csv.sniff, imu_csv.write, ImuSeries, (".csv",)),
        Format(ic3_log.NAME, ic3_log.read, True, ic3_log.sniff, ic3_log.write, AttitudeSeries, (".ic3.csv",)),
        Format(vicon_csv.NAME, vicon_csv.read, True, vicon_csv.sniff, vicon_csv.write, MarkerSeries, (".csv",)),
        Format(c3d.NAME, c3d.read, False, c3d.sniff_bytes, c3d.write, MarkerSeries, (".c3d",)),
        Format(broad.NAME, broad.read, False, broad.sniff_bytes, None, None, (".hdf5", ".h5")),
        Format(can_log.NAME, can_log.read, False, can_log.sniff_bytes, can_log.write, ImuSeries, (".blf", ".asc", ".can.csv", ".log")),
        Format(tum.NAME, tum.read, True, tum.sniff, tum.write, AttitudeSeries, (".tum", ".txt")),
        Format(rosbag.NAME, rosbag.read, False, rosbag.sniff_bytes, None, None, (".bag",)),
        Format(euroc.NAME, euroc.read, False, lambda head: False, None, None, ()),
    )
}

#: What a binary-format library may raise on a damaged file; turned into ImubenchError.
_LIBRARY_ERRORS = (OSError, ValueError, KeyError, RuntimeError, TypeError, IndexError, struct.error, MemoryError)


def detect(path: str | os.PathLike[str]) -> Format:
    """The format of ``path``, from its first bytes (binary) or first content line (text); a folder is
    a ROS 2 bag (``metadata.yaml``) or a EuRoC/ASL dataset (``mav0/``)."""
    p = Path(path)
    if p.is_dir():
        if rosbag.is_bag(p):
            return FORMATS[rosbag.NAME]
        if euroc.root_of(p) is not None:
            return FORMATS[euroc.NAME]
        raise ImubenchError("a folder is read only as a ROS 2 bag (with metadata.yaml) or a EuRoC/ASL dataset (with mav0/): "
                            "this one is neither (a recording folder is scored with `imubench score DIR`)", source=p)
    p = regular_file(path)
    try:
        with open(p, "rb") as fh:
            head = fh.read(8192)
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=p) from None
    if broad.sniff_bytes(head):
        return FORMATS[broad.NAME]
    if p.suffix.lower() == ".c3d" or (c3d.sniff_bytes(head) and b"\x00" in head):
        return FORMATS[c3d.NAME]
    if can_log.sniff_bytes(head):
        return FORMATS[can_log.NAME]
    if rosbag.sniff_bytes(head):
        return FORMATS[rosbag.NAME]
    text = head.decode("utf-8-sig", errors="replace")
    lines = text.splitlines()
    found = first_content_line(lines)
    if found is not None:
        for fmt in FORMATS.values():
            if fmt.text and fmt.sniff(found[1]):
                return fmt
    raise ImubenchError(
        "unrecognised file format: expected a header t_s,qw,qx,qy,qz (attitude CSV), t_s,gyr_x_rad_s,... (raw IMU"
        " CSV), host_time_s,yaw_deg,pitch_deg,roll_deg (InertiaCube3 log), a Vicon Nexus CSV export"
        " (Trajectories), a C3D file, a BROAD HDF5 file, a WB-3 CAN log, a TUM trajectory (timestamp tx ty tz qx qy qz qw)"
        " or a ROS 1 bag (a ROS 2 bag or a EuRoC dataset is a folder)",
        source=p,
    )


def read(path: str | os.PathLike[str], *, format: str | None = None) -> Recording:
    """Read any supported file into a :class:`Recording` (format detected unless given)."""
    if format is not None and format not in FORMATS:
        raise ImubenchError(f"unknown format {format!r}: expected one of {sorted(FORMATS)}")
    if not Path(path).is_dir():
        regular_file(path)
    fmt = FORMATS[format] if format else detect(path)
    if fmt.text:
        return fmt.read(path)
    try:
        return fmt.read(path)
    except ImubenchError:
        raise
    except _LIBRARY_ERRORS as err:
        raise ImubenchError(f"not a readable {fmt.name} file: {type(err).__name__}: {err}", source=path) from None


def split_stream(spec: str) -> tuple[str, str | None]:
    """``"FILE#STREAM"`` -> (``FILE``, ``STREAM``); ``"FILE"`` -> (``FILE``, None); a bag's ``"BAG#/ns/topic"``
    -> (``BAG``, ``/ns/topic``)."""
    path, sep, stream = spec.rpartition("#")
    if not sep or not stream or ("/" in stream and not stream.startswith("/")):  # a ROS topic starts with /
        return spec, None
    return path, stream


def read_stream(spec: str, kind: type) -> tuple[Series, Recording]:
    """The stream of ``kind`` in ``FILE`` or ``FILE#STREAM``, and the recording it came from."""
    path, stream = split_stream(spec)
    recording = read(path)
    return recording.pick(kind, stream), recording


def write(
    series: Series, path: str | os.PathLike[str], *, format: str | None = None, overwrite: bool = False, **options: Any
) -> Format:
    """Write one series; the format is ``format``, or the one that the suffix and the series type pick."""
    p = Path(path)
    if format is not None:
        if format not in FORMATS or FORMATS[format].write is None:
            writable = sorted(n for n, f in FORMATS.items() if f.write)
            raise ImubenchError(f"cannot write format {format!r}: expected one of {writable}")
        fmt = FORMATS[format]
    else:
        name = p.name.lower()
        matches = [
            f
            for f in FORMATS.values()
            if f.write and f.series_type is not None and isinstance(series, f.series_type) and name.endswith(f.suffixes)
        ]
        matches.sort(key=lambda f: -max(len(s) for s in f.suffixes if name.endswith(s)))
        if not matches:
            raise ImubenchError(f"no format writes a {type(series).__name__} to {p.name}: pass format=", source=p)
        fmt = matches[0]
    fmt.write(series, p, overwrite=overwrite, **options)
    return fmt


__all__ = ["FORMATS", "Format", "describe_file", "detect", "read", "read_json", "read_stream", "split_stream", "write"]
