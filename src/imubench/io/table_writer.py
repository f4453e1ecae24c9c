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
    a long table with cells of other kinds has its second half formatted by a forked process meanwhile
    (:func:`in_child`) and copied in after the first, the same text."""
    n = len(columns[0]) if columns else 0
    name = getattr(fh, "name", None)
    if _numeric(columns) and n * len(columns) >= ARROW_MIN_CELLS:  # many numbers alone: pyarrow, which lets go of the GIL,
        _append_arrow_blocks(fh, columns, n)  # formats the blocks two threads at a time
        return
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
    """Rows ``start`` to ``stop - 1`` of ``columns``, formatted a block of rows at a time (:func:`fmt`)."""
    for lo in range(start, stop, WRITE_ROWS):
        hi = min(lo + WRITE_ROWS, stop)
        cells = [_cells(c[lo:hi]) for c in columns]
        fh.write("\n".join(map(",".join, zip(*cells))) + "\n")


def _append_arrow_blocks(fh: IO, columns: Sequence[NDArray], n: int) -> None:
    """The rows of numeric ``columns`` (:func:`_arrow_rows`), a block of :data:`ARROW_ROWS` at a time, formatted by a
    thread per core and written in order; at most two blocks of text held at once beyond the one being written."""
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor

    starts = range(0, n, ARROW_ROWS)
    workers = min(2, os.cpu_count() or 1, len(starts))
    if workers <= 1:
        for lo in starts:
            fh.write(_arrow_rows([c[lo : lo + ARROW_ROWS] for c in columns]))
        return
    with ThreadPoolExecutor(workers, thread_name_prefix="imubench-rows") as pool:
        pending: deque = deque()
        for lo in starts:
            pending.append(pool.submit(_arrow_rows, [c[lo : lo + ARROW_ROWS] for c in columns]))
            if len(pending) >= workers:
                fh.write(pending.popleft().result())
        while pending:
            fh.write(pending.popleft().result())


def _numeric(columns: Sequence[Any]) -> bool:
    """Whether every column is a numpy array of floats or booleans (what :func:`_arrow_rows` writes)."""
    return bool(columns) and all(isinstance(c, np.ndarray) and c.dtype.kind in "fb" for c in columns)


def _arrow_rows(columns: Sequence[NDArray]) -> str:
    """The rows of numeric ``columns`` as text, by pyarrow's CSV writer: each float as the shortest text that reads back
    to it (the digits of ``repr``; positional down to 1e-7 and without a trailing ``.0``: ``1`` for 1.0, ``0.00001``
    for 1e-05), NaN as an empty cell, booleans as 0/1. Four times faster than :func:`fmt`, the same numbers read back."""
    import io

    import pyarrow as pa
    import pyarrow.csv as pcsv

    arrays = [pa.array(c.astype(np.int8)) if c.dtype == bool else pa.array(np.asarray(c, dtype=float), from_pandas=True) for c in columns]
    table = pa.Table.from_arrays(arrays, names=[f"c{k}" for k in range(len(arrays))])
    out = io.BytesIO()
    pcsv.write_csv(table, out, pcsv.WriteOptions(include_header=False, quoting_style="none", batch_size=ARROW_ROWS))
    return out.getvalue().decode("ascii")


#: Rows formatted together by :func:`write_rows`.
WRITE_ROWS = 65536
#: Rows of numbers pyarrow formats together (:func:`_append_arrow_blocks`): a few MB of text per block in flight.
ARROW_ROWS = 16384
#: A table of numbers with at least this many cells is written by pyarrow; a smaller one by :func:`fmt`, which spares
#: its process pyarrow's import (40 MB: a simulation's InertiaCube3 log, 10 minutes at 40 Hz, has 100,000 cells).
ARROW_MIN_CELLS = 250_000


def _cells(column: Any) -> Sequence[str]:
    if isinstance(column, np.ndarray):
        if column.dtype == bool:
            return np.where(column, "1", "0").tolist()
        return fmt(column)
    return column
