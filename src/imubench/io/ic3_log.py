"""InertiaCube3 log: the host's receive time and the device's Euler angles in degrees.

Columns (comma-separated, one header line, optional ``# key: value`` lines above it)::

    host_time_s,yaw_deg,pitch_deg,roll_deg

* ``host_time_s``: seconds on the host computer's clock when the sample was received
  (the InertiaCube3 is read over USB at an irregular ~40 Hz, so intervals vary).
* ``yaw_deg, pitch_deg, roll_deg``: the device's ``Euler[3]`` output as the isense
  library gives it: intrinsic Z-Y'-X'' (yaw, pitch, roll) of the sensor frame relative
  to its earth frame (x north, y east, z down), degrees.

The reader turns the angles into ``q_ic3earth_ic3`` with
:func:`imubench.core.rotations.from_euler_zyx` (the paper's eq. 13).
"""

from __future__ import annotations

import os

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.rotations import from_euler_zyx, to_euler_zyx
from imubench.core.series import AttitudeSeries, Recording
from imubench.io.files import new_text_file
from imubench.io.format import Format, by_first_line
from imubench.io.table_writer import TableAppender, fmt, write_rows
from imubench.io.tables import at_lines, read_table

NAME = "ic3-log"
COLUMNS = ("host_time_s", "yaw_deg", "pitch_deg", "roll_deg")
STREAM = "ic3"
#: The range of each Euler angle the isense library gives, degrees (yaw may come as 0-360).
RANGES_DEG = {"yaw_deg": (-180.0, 360.0), "pitch_deg": (-90.0, 90.0), "roll_deg": (-180.0, 180.0)}
PARENT = "ic3_earth_ned"
CHILD = "ic3_sensor"


def sniff(header: str) -> bool:
    return [c.strip() for c in header.split(",")][:1] == ["host_time_s"]


def read(path: str | os.PathLike[str]) -> Recording:
    """One ``AttitudeSeries`` stream named ``ic3`` (``q_ic3earth_ic3`` on the host clock)."""
    table = read_table(path, required=COLUMNS, what="InertiaCube3 log")
    ypr = np.column_stack([table.columns[c] for c in COLUMNS[1:]])
    for j, (name, (lo, hi)) in enumerate(RANGES_DEG.items()):
        bad = (ypr[:, j] < lo) | (ypr[:, j] > hi)
        if bad.any():
            k = int(np.argmax(bad))
            raise ImubenchError(f"column {name!r}: expected an angle in degrees within [{lo:g}, {hi:g}], got {ypr[k, j]:.6g}",
                                source=table.path, line=int(table.lines[k]))
    meta = dict(table.meta)
    span = np.ptp(ypr, axis=0)
    if len(ypr) >= 100 and np.abs(ypr).max() <= np.pi + 1e-9 and span.max() > 0.05:
        meta["findings"] = [*meta.get("findings", []), {"check": "units", "message": (
            f"every angle is within +-{np.abs(ypr).max():.3f} deg over {len(ypr)} samples: radians written as degrees? "
            "(the InertiaCube3 log holds degrees)")}]
    with at_lines(table.path, table.lines):
        series = AttitudeSeries(
            table.columns["host_time_s"],
            from_euler_zyx(ypr, degrees=True),
            parent=table.meta.get("parent_frame", PARENT),
            child=table.meta.get("child_frame", CHILD),
            source=str(table.path),
            clock=table.meta.get("clock", "ic3_host"),
        )
    return Recording({STREAM: series}, metadata=meta, source=str(table.path))


def write(series: AttitudeSeries, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``series`` as Euler angles in degrees (the rotation round-trips to ~1e-12 rad)."""
    ypr = to_euler_zyx(series.q_wxyz, degrees=True)
    with new_text_file(path, overwrite=overwrite) as fh:
        write_rows(fh, COLUMNS, [series.t_s, *(ypr[:, j] for j in range(3))], _meta(series.parent, series.child, series.clock))


def _meta(parent: str, child: str, clock: str) -> dict[str, str]:
    return {"parent_frame": parent, "child_frame": child, "clock": clock or "ic3_host"}


def _columns(t_s, ypr_deg) -> list[list[str]]:
    return [fmt(t_s), *(fmt(ypr_deg[:, j]) for j in range(3))]


class Appender(TableAppender):
    """An InertiaCube3 log written while it is recorded (see :class:`~imubench.io.table_writer.TableAppender`)."""

    def __init__(self, path: str | os.PathLike[str], *, clock: str = "ic3_host", overwrite: bool = False) -> None:
        super().__init__(path, COLUMNS, _meta(PARENT, CHILD, clock), overwrite=overwrite)

    def add(self, host_time_s, ypr_deg) -> None:
        """Append samples: host times (T,) in seconds and (T, 3) yaw, pitch, roll in degrees."""
        self.append(_columns(np.asarray(host_time_s), np.asarray(ypr_deg).reshape(-1, 3)))


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=True,
                detect=by_first_line(sniff),
                write=write,
                series_type=AttitudeSeries,
                suffixes=(".ic3.csv",),
                describes="host_time_s,yaw_deg,pitch_deg,roll_deg (InertiaCube3 log)")
