"""RepoIMU trials (Szczesna et al., "Reference data set for accuracy evaluation of orientation estimation algorithms
for inertial motion capture systems", ICCVG 2016): one semicolon-separated file per trial (a T-stick or a pendulum
segment), two header rows, then one row per sample::

    Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Gyroscope;;;IMU Magnetometer;;;
    ;W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;
    0.01;1;-0.00013107;9.5441e-005;6.4336e-005;-0.018884;0.21893;9.8004;0.007174;-0.008873;0.005772;-0.16554;0.35674;-0.88974

It is read as two streams on the file's one clock (the dataset's authors synchronised them), ``vicon`` and ``imu``:

* ``vicon``: an :class:`AttitudeSeries` ``q_repoimuworld_stick`` from the Vicon quaternion (W, X, Y, Z): the stick's
  attitude in the dataset's reference world, which is the stick's first pose (the quaternion is 1 at the start), so its
  +z is not vertical: physics measures that tilt (``world_tilted``);
* ``imu``: an :class:`ImuSeries` in frame ``repoimu_imu``: the accelerometer (m/s^2), the gyroscope (rad/s) and the
  magnetometer in arbitrary units (the dataset normalises it: about 1), read with ``mag_units="arbitrary"``.

A trial is scored with ``T.csv#vicon`` as the reference and ``T.csv#imu`` as a raw device (docs/formats.md).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, Recording, as_recorded_quaternions, as_recorded_stamps
from imubench.io.format import Format, by_first_line
from imubench.io.tables import at_lines, parse_number, read_text_lines

NAME = "repoimu"
#: The first header row's first two cells, and the second row's cells, as the dataset writes them.
FIRST = ("Time (s)", "Vicon Orientation")
SECOND = ("", "W", "X", "Y", "Z", "X", "Y", "Z", "X", "Y", "Z", "X", "Y", "Z")
COLUMNS = ("time", "vicon_w", "vicon_x", "vicon_y", "vicon_z", "acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z",
           "mag_x", "mag_y", "mag_z")
ATTRIBUTION = ("RepoIMU: A. Szczesna, P. Skurowski, P. Pruszowski, D. Peszor, M. Paszkuta, K. Wojciechowski, Reference data set "
               "for accuracy evaluation of orientation estimation algorithms for inertial motion capture systems, ICCVG 2016")


def _sniff(first_line: str) -> bool:
    cells = [c.strip() for c in first_line.split(";")]
    return tuple(cells[:2]) == FIRST


def _cells(text: str) -> list[str]:
    cells = text.split(";")
    return cells[:-1] if len(cells) == len(COLUMNS) + 1 and not cells[-1].strip() else cells


def read(path: str | os.PathLike[str]) -> Recording:
    """A RepoIMU trial's ``vicon`` and ``imu`` streams (see the module)."""
    p = Path(path)
    findings: list[dict[str, str]] = []
    lines = read_text_lines(p, findings)
    if len(lines) < 2 or not _sniff(lines[0]):
        raise ImubenchError(f"expected RepoIMU's first header row, starting {';'.join(FIRST)!r}", source=p, line=1)
    second = tuple(c.strip() for c in _cells(lines[1]))
    if second != SECOND:
        raise ImubenchError(f"expected RepoIMU's second header row {';'.join(SECOND)!r}, got {lines[1].strip()!r}", source=p, line=2)
    rows = [i for i in range(2, len(lines)) if lines[i].strip()]
    if not rows:
        raise ImubenchError("expected at least one data row after the two header rows", source=p)
    n = len(COLUMNS)
    try:  # every row at once; a row that is not 14 finite numbers is found, and named, by the loop below
        data = np.array(";".join(";".join(_cells(lines[i])) for i in rows).split(";"), dtype=float).reshape(len(rows), n)
        ok = bool(np.isfinite(data).all())
    except ValueError:
        ok = False
    if not ok:
        parsed = []
        for i in rows:
            cells = _cells(lines[i])
            if len(cells) != n:
                raise ImubenchError(f"expected {n} semicolon-separated values ({', '.join(COLUMNS)}), got {len(cells)}", source=p,
                                    line=i + 1)
            parsed.append([parse_number(c, path=p, line=i + 1, column=COLUMNS[j]) for j, c in enumerate(cells)])
        data = np.array(parsed)
    at = np.array(rows, dtype=np.int64) + 1
    keep, stamped = as_recorded_stamps(data[:, 0])  # a stamp given twice: the first row kept, with a finding
    data, at = data[keep], at[keep]
    with at_lines(p, at):
        q, normed = as_recorded_quaternions(data[:, 1:5], str(p))  # within 10 % of unit norm: normalised, with a finding
        vicon = AttitudeSeries(data[:, 0], q, parent="repoimu_world", child="repoimu_stick", source=f"{p}#vicon", clock="repoimu")
        imu = ImuSeries(data[:, 0], data[:, 8:11], data[:, 5:8], data[:, 11:14], frame="repoimu_imu", source=f"{p}#imu",
                        clock="repoimu", mag_units="arbitrary")
    return Recording({"vicon": vicon, "imu": imu}, metadata={"dataset": "repoimu", "attribution": ATTRIBUTION,
                                                             "findings": [*findings, *stamped, *normed]}, source=str(p))


def write(recording: Recording, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """A recording's ``vicon`` and ``imu`` streams (on one clock, sample for sample) as a RepoIMU trial file: what the
    tests write from a virtual-lab trial to read it back."""
    from imubench.io.results import write_text

    vicon, imu = recording.streams["vicon"], recording.streams["imu"]
    if not (isinstance(vicon, AttitudeSeries) and isinstance(imu, ImuSeries)) or not np.array_equal(vicon.t_s, imu.t_s):
        raise ImubenchError("expected an attitude stream 'vicon' and an IMU stream 'imu' on the same stamps", source=path)
    if imu.mag_uT is None:
        raise ImubenchError("a RepoIMU trial has a magnetometer: the IMU stream has none", source=path)
    body = np.column_stack([vicon.t_s, vicon.q_wxyz, imu.acc_m_s2, imu.gyr_rad_s, imu.mag_uT])
    text = ";".join((*FIRST, "", "", "", "IMU Acceleration", "", "", "IMU Gyroscope", "", "", "IMU Magnetometer", "", "", "")) + "\n"
    text += ";".join(SECOND) + ";\n" + "\n".join(";".join(repr(float(v)) for v in row) for row in body) + "\n"
    write_text(text, Path(path), overwrite=overwrite)


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=True,
                detect=by_first_line(_sniff),
                write=None,
                series_type=None,
                suffixes=(),
                describes="a RepoIMU trial (semicolon CSV: time; Vicon quaternion W X Y Z; accelerometer; gyroscope; magnetometer)",
                pairs=("vicon", "imu"))
