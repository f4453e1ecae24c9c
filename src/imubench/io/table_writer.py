"""Writing text tables: numbers formatted as they read back, whole tables and tables appended to a row
block at a time (a long table by two processes, :mod:`imubench.io.parallel`).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.io.parallel import in_child, worth_forking


class TableAppender:
    """A text table written while it grows, for recorders: nothing is lost to a killed process
    but the rows not yet appended.

    The file is created exclusively (unless ``overwrite``); the comment lines and the header
    are written at once, and each :meth:`append` writes whole lines in one ``write`` call on
    an unbuffered descriptor, so the file always ends with a complete line that the
    format's reader loads.
    """

    def __init__(self, path: str | os.PathLike[str], header: Sequence[str], meta: dict[str, str] | None = None, *, overwrite: bool = False) -> None:
        self.path = Path(path)
        self.rows = 0
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
        try:
            self._fd: int | None = os.open(self.path, flags, 0o644)
        except FileExistsError:
            raise ImubenchError("the file exists; refusing to overwrite it", option="overwrite", source=self.path) from None
        except OSError as err:
            raise ImubenchError(f"cannot create the file: {err.strerror or err}", source=self.path) from None
        lines = [f"# {key}: {value}\n" for key, value in (meta or {}).items()]
        self._write("".join(lines) + ",".join(header) + "\n")

    def _write(self, text: str) -> None:
        if self._fd is None:
            raise ImubenchError("the table is closed", source=self.path)
        os.write(self._fd, text.encode("utf-8"))

    def append(self, columns: Sequence[Sequence[str]]) -> None:
        """Append rows given as columns of pre-formatted cells (:func:`fmt`)."""
        rows = [",".join(row) for row in zip(*columns)]
        if rows:
            self._write("\n".join(rows) + "\n")
            self.rows += len(rows)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> TableAppender:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def fmt(values: NDArray[np.float64]) -> list[str]:
    """Shortest round-trip text of each value (``repr``); NaN as an empty cell. The list's own ``repr`` formats
    every value in one call, five times faster than a ``repr`` per value, to the same text."""
    v = np.asarray(values, dtype=float).ravel()
    if len(v) == 0:
        return []
    cells = repr(v.tolist())[1:-1].split(", ")
    nan = np.isnan(v)
    if nan.any():
        for k in np.flatnonzero(nan).tolist():
            cells[k] = ""
    return cells


def write_rows(fh: IO, header: Sequence[str], columns: Sequence[Any], meta: dict[str, str] | None = None) -> None:
    """Write ``# key: value`` lines, a header and the rows. A column is pre-formatted cells, or a numpy array:
    floats as :func:`fmt` writes them, booleans as 0/1; arrays are formatted a block of rows at a time, so a
    long table never exists as text all at once."""
    for key, value in (meta or {}).items():
        fh.write(f"# {key}: {value}\n")
    fh.write(",".join(header) + "\n")
    append_rows(fh, columns)


def append_rows(fh: IO, columns: Sequence[Any]) -> None:
    """Write the rows of ``columns`` (as :func:`write_rows` does, without a header), a block of rows at a time;
    a long table's second half is formatted by a forked process meanwhile (:func:`in_child`) and copied in
    after the first, the same text."""
    n = len(columns[0]) if columns else 0
    name = getattr(fh, "name", None)
    if not isinstance(name, str) or not worth_forking(n):  # a file of its own to put the part beside
        _append_block_rows(fh, columns, 0, n)
        return
    folder = Path(name).parent
    half = n // 2
    fd, name = tempfile.mkstemp(prefix=".rows.", suffix=".part", dir=folder)
    os.close(fd)
    part = Path(name)
    try:
        def second_half() -> None:
            with open(part, "w", encoding="utf-8", newline="\n") as out:
                _append_block_rows(out, columns, half, n)

        wait = in_child(second_half, what=f"the rows {half}-{n - 1} of {name}")
        try:
            _append_block_rows(fh, columns, 0, half)
        finally:
            wait()
        with open(part, encoding="utf-8", newline="") as src:
            while block := src.read(8 << 20):
                fh.write(block)
    finally:
        part.unlink(missing_ok=True)


def _append_block_rows(fh: IO, columns: Sequence[Any], start: int, stop: int) -> None:
    """Rows ``start`` to ``stop - 1`` of ``columns``, formatted a block of rows at a time."""
    for lo in range(start, stop, WRITE_ROWS):
        hi = min(lo + WRITE_ROWS, stop)
        cells = [_cells(c[lo:hi]) for c in columns]
        fh.write("\n".join(map(",".join, zip(*cells))) + "\n")


#: Rows formatted together by :func:`write_rows`.
WRITE_ROWS = 65536


def _cells(column: Any) -> Sequence[str]:
    if isinstance(column, np.ndarray):
        if column.dtype == bool:
            return np.where(column, "1", "0").tolist()
        return fmt(column)
    return column
