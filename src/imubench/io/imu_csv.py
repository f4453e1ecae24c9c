"""Generic raw IMU CSV: seconds, rad/s, m/s^2 and (optionally) microtesla.

Header (the three ``mag_*`` columns are optional, all or none)::

    t_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,mag_x_uT,mag_y_uT,mag_z_uT

Optional comment lines above it: ``# frame: NAME`` (the sensor frame) and ``# clock: NAME``.
The accelerometer column is specific force (about +9.81 m/s^2 on the up axis at rest).
"""

from __future__ import annotations

import os

import numpy as np

from imubench.core.series import ImuSeries, Recording
from imubench.io._text import at_lines, fmt, new_text_file, read_table, write_rows

NAME = "imu-csv"
GYR = ("gyr_x_rad_s", "gyr_y_rad_s", "gyr_z_rad_s")
ACC = ("acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2")
MAG = ("mag_x_uT", "mag_y_uT", "mag_z_uT")
COLUMNS = ("t_s", *GYR, *ACC)
STREAM = "imu"


def sniff(header: str) -> bool:
    cells = [c.strip() for c in header.split(",")]
    return cells[:1] == ["t_s"] and GYR[0] in cells


def read(path: str | os.PathLike[str]) -> Recording:
    """One ``ImuSeries`` stream named ``imu``."""
    table = read_table(path, required=COLUMNS, optional_groups=[MAG], what="raw IMU CSV")
    cols = table.columns
    with at_lines(table.path, table.lines):
        series = ImuSeries(
            cols["t_s"],
            np.column_stack([cols[c] for c in GYR]),
            np.column_stack([cols[c] for c in ACC]),
            np.column_stack([cols[c] for c in MAG]) if MAG[0] in cols else None,
            frame=table.meta.get("frame", "sensor"),
            source=str(table.path),
            clock=table.meta.get("clock", ""),
        )
    return Recording({STREAM: series}, metadata=dict(table.meta), source=str(table.path))


def write(series: ImuSeries, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``series``; round-trips exactly."""
    header = list(COLUMNS)
    cols = [fmt(series.t_s), *(fmt(series.gyr_rad_s[:, j]) for j in range(3)), *(fmt(series.acc_m_s2[:, j]) for j in range(3))]
    if series.mag_uT is not None:
        header += MAG
        cols += [fmt(series.mag_uT[:, j]) for j in range(3)]
    meta = {"frame": series.frame}
    if series.clock:
        meta["clock"] = series.clock
    with new_text_file(path, overwrite=overwrite) as fh:
        write_rows(fh, header, cols, meta)
