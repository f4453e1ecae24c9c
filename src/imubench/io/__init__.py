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
``repoimu``               repoimu          RepoIMU trial: semicolon CSV of Vicon quaternion and raw IMU
========================  ===============  ==================================================

Each module ends with its :class:`~imubench.io.format.Format` (``FORMAT``: its reader, its detection, its
writer); :data:`FORMATS` is the registry of them (:data:`BUILTIN`, then the entry points of group
``imubench.formats``), and detection asks every one (a file two formats claim is an error). Adding a format is one module and one
:data:`BUILTIN` line, or, from another package, one entry point.

:func:`read` returns a :class:`~imubench.core.series.Recording`; :func:`write` writes one
series in a format chosen by name or by the series type and the file suffix, and never
replaces an existing file unless asked.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.core.registry import Registry
from imubench.core.series import Recording, Series
from imubench.io.files import describe_file, read_json, regular_file
from imubench.io.format import Format, Probe
from imubench.io.tables import first_content_line

#: The built-in formats: name -> the module attribute that holds its :class:`~imubench.io.format.Format` (detection
#: asks every one: the order is only the order errors list them in).
BUILTIN: dict[str, str] = {
    "broad-hdf5": "imubench.io.broad:FORMAT",
    "c3d": "imubench.io.c3d:FORMAT",
    "wb3-can": "imubench.io.can_log:FORMAT",
    "ros-bag": "imubench.io.rosbag:FORMAT",
    "euroc": "imubench.io.euroc:FORMAT",
    "repoimu": "imubench.io.repoimu:FORMAT",
    "attitude-csv": "imubench.io.attitude_csv:FORMAT",
    "imu-csv": "imubench.io.imu_csv:FORMAT",
    "ic3-log": "imubench.io.ic3_log:FORMAT",
    "vicon-csv": "imubench.io.vicon_csv:FORMAT",
    "tum": "imubench.io.tum:FORMAT",
}
ENTRY_POINT_GROUP = "imubench.formats"


#: The formats by name (built-in, then entry points'), each imported when first used.
FORMATS: Registry[Format] = Registry(ENTRY_POINT_GROUP, BUILTIN, "format", Format)

#: What a binary-format library may raise on a damaged file; turned into ImubenchError.
_LIBRARY_ERRORS = (OSError, ValueError, KeyError, RuntimeError, TypeError, IndexError, struct.error, MemoryError)


def _probe(path: str | os.PathLike[str]) -> Probe:
    p = Path(path)
    if p.is_dir():
        return Probe(p, True)
    p = regular_file(path)
    try:
        with open(p, "rb") as fh:
            head = fh.read(8192)
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=p) from None
    found = first_content_line(head.decode("utf-8-sig", errors="replace").splitlines())
    return Probe(p, False, head, found[1] if found is not None else None)


def detect(path: str | os.PathLike[str]) -> Format:
    """The format of ``path``: the one of :data:`FORMATS` whose :attr:`~imubench.io.format.Format.detect` takes it (from
    a file's first bytes and first content line; a folder is a ROS 2 bag or a EuRoC/ASL dataset). Every format is
    asked, so their order does not matter: a path two formats claim is an error naming both."""
    probe = _probe(path)
    formats = [FORMATS[name] for name in FORMATS]
    claimed = [fmt for fmt in formats if fmt.detect(probe)]
    if len(claimed) > 1:
        raise ImubenchError(f"the formats {[f.name for f in claimed]} each take this file: name one (format=, or the manifest's "
                            "format)", source=probe.path)
    if claimed:
        return claimed[0]
    if probe.is_dir:
        raise ImubenchError("a folder is read only as " + " or ".join(f.folder_describes for f in formats if f.folder_describes) + ": this "
                            "one is none of them (a recording folder is scored with `imubench score DIR`)", source=probe.path)
    described = [f.describes for f in formats if f.describes]
    raise ImubenchError(f"unrecognised file format: expected {', '.join(described[:-1])} or {described[-1]}", source=probe.path)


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


def read_stream(spec: str, kind: type | Callable[[Recording, str | None], type]) -> tuple[Series, Recording]:
    """The stream of ``kind`` in ``FILE`` or ``FILE#STREAM``, and the recording it came from. ``kind`` is a series
    type, or what picks one from the recording and the stream's name (None: unnamed), e.g. markers where the
    file has no attitude."""
    path, stream = split_stream(spec)
    key = _identity(path)
    recording = _LAST.get(key) if key is not None else None
    if recording is None:
        recording = read(path)
        _LAST.clear()
        if key is not None:
            _LAST[key] = recording
    wanted = kind if isinstance(kind, type) else kind(recording, stream)
    return recording.pick(wanted, stream), recording


#: The recording :func:`read_stream` read last, by :func:`_identity`: a reference and a device in one file (a
#: BROAD file, a bag: ``FILE#optical`` beside ``FILE#imu``) are read once. Recordings are never changed in place.
_LAST: dict[tuple, Recording] = {}


def _identity(path: str) -> tuple | None:
    """What says a file (or a bag folder's files) is the one read before: path, inode, size and time of change of
    each; None where it cannot be told (the file is read again)."""
    try:
        p = Path(path).absolute()
        files = sorted(p.iterdir()) if p.is_dir() else [p]
        return tuple((str(f), st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns) for f in files for st in (f.stat(),))
    except OSError:
        return None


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


__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "FORMATS", "Format", "Probe", "describe_file", "detect", "read", "read_json", "read_stream",
           "split_stream", "write"]
