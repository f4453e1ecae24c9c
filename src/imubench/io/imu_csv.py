"""Generic raw IMU CSV: seconds, rad/s, m/s^2 and (optionally) microtesla.

Header (the three ``mag_*`` columns are optional, all or none)::

    t_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,mag_x_uT,mag_y_uT,mag_z_uT

A magnetometer in arbitrary units (normalised, raw counts) is ``mag_x_au,mag_y_au,mag_z_au``: only its
direction is used (:class:`~imubench.core.series.ImuSeries` ``mag_units="arbitrary"``).

Optional comment lines above it: ``# frame: NAME`` (the sensor frame) and ``# clock: NAME``.
The accelerometer column is specific force (about +9.81 m/s^2 on the up axis at rest).
"""

from __future__ import annotations

import os

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import ImuSeries, Recording, as_recorded_stamps
from imubench.io.files import new_text_file
from imubench.io.format import Format, by_first_line
from imubench.io.table_writer import TableAppender, fmt, write_rows
from imubench.io.tables import at_lines, read_table

NAME = "imu-csv"
GYR = ("gyr_x_rad_s", "gyr_y_rad_s", "gyr_z_rad_s")
ACC = ("acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2")
MAG = ("mag_x_uT", "mag_y_uT", "mag_z_uT")
MAG_AU = ("mag_x_au", "mag_y_au", "mag_z_au")
COLUMNS = ("t_s", *GYR, *ACC)
STREAM = "imu"


def sniff(header: str) -> bool:
    cells = [c.strip() for c in header.split(",")]
    return cells[:1] == ["t_s"] and GYR[0] in cells


def read(path: str | os.PathLike[str]) -> Recording:
    """One ``ImuSeries`` stream named ``imu``."""
    table = read_table(path, required=COLUMNS, optional_groups=[MAG, MAG_AU], what="raw IMU CSV")
    cols = table.columns
    if MAG[0] in cols and MAG_AU[0] in cols:
        raise ImubenchError("expected the magnetometer once, in microtesla (mag_*_uT) or arbitrary units (mag_*_au), not both",
                            source=table.path)
    mag = next((group for group in (MAG, MAG_AU) if group[0] in cols), None)
    keep, findings = as_recorded_stamps(cols["t_s"])  # a stamp given twice: the first row kept
    table = table.rows(keep)
    cols = table.columns
    with at_lines(table.path, table.lines):
        series = ImuSeries(
            cols["t_s"],
            np.column_stack([cols[c] for c in GYR]),
            np.column_stack([cols[c] for c in ACC]),
            np.column_stack([cols[c] for c in mag]) if mag else None,
            frame=table.meta.get("frame", "sensor"),
            source=str(table.path),
            clock=table.meta.get("clock", ""),
            mag_units="arbitrary" if mag == MAG_AU else None,
        )
    return Recording({STREAM: series}, metadata=table.meta_with(findings), source=str(table.path))


def _header_and_meta(frame: str, clock: str, mag: bool, arbitrary: bool = False) -> tuple[list[str], dict[str, str]]:
    meta = {"frame": frame} | ({"clock": clock} if clock else {})
    return list(COLUMNS) + (list(MAG_AU if arbitrary else MAG) if mag else []), meta


def _columns(t_s, gyr, acc, mag) -> list[list[str]]:
    cols = [fmt(t_s), *(fmt(gyr[:, j]) for j in range(3)), *(fmt(acc[:, j]) for j in range(3))]
    return cols + ([fmt(mag[:, j]) for j in range(3)] if mag is not None else [])


def write(series: ImuSeries, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``series``; round-trips exactly (a magnetometer of arbitrary units as ``mag_*_au``, at its nominal scale)."""
    header, meta = _header_and_meta(series.frame, series.clock, series.mag_uT is not None, series.mag_units != "uT")
    sensors = [series.gyr_rad_s, series.acc_m_s2] + ([series.mag_uT] if series.mag_uT is not None else [])
    with new_text_file(path, overwrite=overwrite) as fh:  # numpy columns: formatted a block of rows at a time
        write_rows(fh, header, [series.t_s, *(v[:, j] for v in sensors for j in range(3))], meta)


class Appender(TableAppender):
    """A raw IMU CSV written while it is recorded (see :class:`~imubench.io.table_writer.TableAppender`)."""

    def __init__(self, path: str | os.PathLike[str], *, frame: str, clock: str = "", mag: bool = True, overwrite: bool = False) -> None:
        header, meta = _header_and_meta(frame, clock, mag)
        super().__init__(path, header, meta, overwrite=overwrite)

    def add(self, t_s, gyr_rad_s, acc_m_s2, mag_uT=None) -> None:
        """Append samples: times (T,), and (T, 3) arrays in rad/s, m/s^2, microtesla."""
        self.append(_columns(np.asarray(t_s), np.asarray(gyr_rad_s), np.asarray(acc_m_s2), None if mag_uT is None else np.asarray(mag_uT)))


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=True,
                detect=by_first_line(sniff),
                write=write,
                series_type=ImuSeries,
                suffixes=(".csv",),
                describes="t_s,gyr_x_rad_s,... (raw IMU CSV)")
