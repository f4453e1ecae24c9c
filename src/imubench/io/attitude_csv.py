"""Generic attitude CSV: ``t_s,qw,qx,qy,qz`` (seconds, scalar-first unit quaternion).

Layout::

    # parent_frame: vicon_world        (optional comment lines "# key: value")
    # child_frame: lframe
    # clock: vicon
    t_s,qw,qx,qy,qz[,MASK...]
    0.00,1.0,0.0,0.0,0.0[,1...]
    0.01,,,,[,0...]                    (a gap: the four quaternion cells empty)

Each row is ``q_parent_child`` at ``t_s``: it rotates child-frame coordinates into the
parent frame. Extra columns are named boolean masks holding 0 or 1 (for example BROAD's
``movement``), usable as a score's ``mask`` by name; or the six columns of an estimator's
stated attitude covariance, ``cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz`` (rad^2, the upper
triangle of :attr:`~imubench.core.series.AttitudeSeries.cov_rad2`: of the error in child-frame
coordinates; 0 in a gap's row), from which a score states the NEES of any filter. A row whose four quaternion
cells are all empty is a gap: a sample that was recorded but has no attitude. Any other
empty, ``nan`` or non-numeric cell is an error.
"""

from __future__ import annotations

import os

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, Recording, as_recorded_quaternions, as_recorded_stamps, check_timestamps
from imubench.io.files import new_text_file
from imubench.io.format import Format, by_first_line
from imubench.io.table_writer import write_rows
from imubench.io.tables import at_lines, read_table

NAME = "attitude-csv"
COLUMNS = ("t_s", "qw", "qx", "qy", "qz")
QUAT = COLUMNS[1:]
STREAM = "attitude"
#: The covariance's columns, the upper triangle row by row, and each one's (row, column) in the 3 x 3 matrix.
COV = ("cov_xx", "cov_xy", "cov_xz", "cov_yy", "cov_yz", "cov_zz")
COV_AT = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def sniff(header: str) -> bool:
    cells = [c.strip() for c in header.split(",")]
    return cells[:1] == ["t_s"] and "qw" in cells


def read(path: str | os.PathLike[str]) -> Recording:
    """One ``AttitudeSeries`` stream named ``attitude``."""
    table = read_table(path, required=COLUMNS, gap_group=QUAT, allow_extra=True, what="attitude CSV")
    keep, findings = as_recorded_stamps(table.columns["t_s"])  # a stamp given twice: the first row kept
    table = table.rows(keep)
    ok = ~table.gap_rows
    masks = {}
    cov_cols = [c for c in table.extra if c in COV]
    if cov_cols and len(cov_cols) != len(COV):
        raise ImubenchError(f"a covariance has the six columns {','.join(COV)}: missing {','.join(c for c in COV if c not in cov_cols)}",
                            source=table.path, line=int(table.lines[0]) - 1 if len(table.lines) else None)  # the header, above the rows
    for name in (c for c in table.extra if c not in COV):
        col = table.columns[name]
        bad = ~np.isin(col, (0.0, 1.0))
        if bad.any():
            raise ImubenchError(
                f"column {name!r}: extra columns are masks and hold 0 or 1, got {col[bad][0]:g}",
                source=table.path,
                line=int(table.lines[np.argmax(bad)]),
            )
        masks[name] = col[ok] == 1.0
    if not ok.any():
        raise ImubenchError("every row is a gap: expected at least one quaternion", source=table.path)
    q = np.column_stack([table.columns[c] for c in QUAT])
    with at_lines(table.path, table.lines):
        q, normed = as_recorded_quaternions(q, str(table.path))
    findings += normed
    t = table.columns["t_s"]
    with at_lines(table.path, table.lines):  # samples and gaps together increase in time
        check_timestamps(t, str(table.path))
    cov = None
    if cov_cols:
        cov = np.empty((int(ok.sum()), 3, 3))
        for name, (i, j) in zip(COV, COV_AT):
            cov[:, i, j] = cov[:, j, i] = table.columns[name][ok]
        diag = np.einsum("nii->ni", cov)
        bad = ~(diag >= 0).all(axis=1)
        if bad.any():
            raise ImubenchError(f"columns cov_xx,cov_yy,cov_zz: a variance is negative ({diag[bad][0].min():g} rad^2): expected a "
                                "covariance", source=table.path, line=int(table.lines[ok][np.argmax(bad)]))
    with at_lines(table.path, table.lines[ok]):
        series = AttitudeSeries(
            t[ok],
            q[ok],
            parent=table.meta.get("parent_frame", "unspecified_parent"),
            child=table.meta.get("child_frame", "unspecified_child"),
            source=str(table.path),
            clock=table.meta.get("clock", ""),
            gap_t_s=t[~ok],
            masks=masks,
            cov_rad2=cov,
        )
    return Recording({STREAM: series}, metadata=table.meta_with(findings), source=str(table.path))


def write(series: AttitudeSeries, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``series`` (gaps as empty rows, masks as 0/1 columns, a stated covariance as its six columns); round-trips
    exactly (a float32 covariance as the float64 of its values)."""
    n_gap = len(series.gap_t_s)
    t = np.concatenate([series.t_s, series.gap_t_s])
    q = np.concatenate([series.q_wxyz, np.full((n_gap, 4), np.nan)])
    masks = {k: np.concatenate([v, np.zeros(n_gap, bool)]) for k, v in series.masks.items()}
    order = np.argsort(t, kind="stable")
    meta = {"parent_frame": series.parent, "child_frame": series.child}
    if series.clock:
        meta["clock"] = series.clock
    cols = [t[order], *(q[order, j] for j in range(4)), *(m[order] for m in masks.values())]  # formatted by write_rows
    names = [*COLUMNS, *masks]
    if series.cov_rad2 is not None:
        cov = np.asarray(series.cov_rad2, dtype=float)
        cols += [np.concatenate([cov[:, i, j], np.zeros(n_gap)])[order] for i, j in COV_AT]
        names += list(COV)
    with new_text_file(path, overwrite=overwrite) as fh:
        write_rows(fh, names, cols, meta)


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=True,
                detect=by_first_line(sniff),
                write=write,
                series_type=AttitudeSeries,
                suffixes=(".csv",),
                describes="a header t_s,qw,qx,qy,qz (attitude CSV)")
