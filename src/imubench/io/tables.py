"""Reading text tables: lines, numbers, the CSV tables of the readers (streamed through pyarrow when long),
and errors that name the file and the 1-based line.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError
from imubench.io.files import read_bytes, regular_file


def cut_short(line: int) -> dict[str, str]:
    """The finding of a file that ends inside its line ``line``, which is not read (see :mod:`imubench.health`)."""
    return {"check": "truncated", "message": f"the file ends inside line {line}, with no line end after it: it may have been "
            "cut short while it was written or copied (every writer of these files ends each line); that line, perhaps cut "
            "inside a number, was not read"}


def read_text_lines(path: str | os.PathLike[str], findings: list[dict[str, str]] | None = None) -> list[str]:
    """The lines of a UTF-8 text file (BOM and line endings stripped). With ``findings``, a file that
    does not end with a line end loses its unfinished last line, and a ``truncated`` finding says so."""
    p = Path(path)
    raw = read_bytes(p)
    if findings is not None and raw and not raw.endswith((b"\n", b"\r")):
        findings.append(cut_short(raw.count(b"\n") + 1))
        raw = raw[: raw.rfind(b"\n") + 1]
    nul = raw.find(b"\x00")
    if nul >= 0:
        line = raw[:nul].count(b"\n") + 1
        raise ImubenchError("expected a text file, found binary data (a NUL byte)", source=p, line=line)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ImubenchError("expected UTF-8 text, found an undecodable byte", source=p, line=line) from None
    return text.splitlines()


def parse_number(cell: str, *, path: Path, line: int, column: str, decimal_comma: bool = False) -> float:
    """A finite float from a table cell, or an error naming the file, line and column."""
    text = cell.strip()
    if decimal_comma:
        text = text.replace(",", ".")
    try:
        value = float(text)
    except ValueError:
        raise ImubenchError(f"column {column!r}: expected a number, got {cell.strip()!r}", source=path, line=line) from None
    if not math.isfinite(value):
        raise ImubenchError(
            f"column {column!r}: expected a finite number, got {cell.strip()!r}"
            " (a missing sample is written as empty cells where the format allows it)",
            source=path,
            line=line,
        )
    return value


@dataclass
class Table:
    """A parsed numeric table.

    Attributes:
        path: the file.
        columns: column name -> float values (NaN where a gap group was empty).
        lines: 1-based line number of each row.
        meta: ``# key: value`` comment lines above the header (and ``findings``, a list of data-health
            findings about the file itself, when there are any: :func:`cut_short`).
        extra: names of the header columns beyond the known ones, in file order.
        gap_rows: boolean per row, true where the gap group was empty.
    """

    path: Path
    columns: dict[str, NDArray[np.float64]]
    lines: NDArray[np.int64]
    meta: dict[str, Any] = field(default_factory=dict)
    extra: list[str] = field(default_factory=list)
    gap_rows: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))

    def rows(self, keep: NDArray[np.intp]) -> Table:
        """The table of the rows ``keep`` (indices, in order)."""
        return Table(self.path, {k: v[keep] for k, v in self.columns.items()}, self.lines[keep], self.meta, self.extra,
                     self.gap_rows[keep] if len(self.gap_rows) else self.gap_rows)

    def meta_with(self, findings: Sequence[dict[str, str]]) -> dict[str, Any]:
        """The table's metadata, ``findings`` (a reader's own) after those it holds."""
        return {**self.meta, "findings": [*self.meta.get("findings", []), *findings]} if findings else dict(self.meta)


def first_content_line(lines: Sequence[str]) -> tuple[int, str] | None:
    """Index and text of the first line that is neither blank nor a ``#`` comment."""
    for i, text in enumerate(lines):
        if text.strip() and not text.lstrip().startswith("#"):
            return i, text
    return None


def read_table(
    path: str | os.PathLike[str],
    *,
    required: Sequence[str],
    optional_groups: Sequence[Sequence[str]] = (),
    gap_group: Sequence[str] = (),
    allow_extra: bool = False,
    what: str = "table",
) -> Table:
    """Parse a comma-separated numeric table with a header line.

    Args:
        path: the file.
        required: column names that must be in the header (any order).
        optional_groups: groups of columns that are either all in the header or all absent.
        gap_group: columns whose cells may be empty together on a row (a gap), never alone.
        allow_extra: keep unknown columns (returned in ``extra``) instead of rejecting them.
        what: the format's name for error messages.

    A table over :data:`STREAM_BYTES` of finite numbers is parsed as it is read (:func:`_streamed_table`);
    anything else, and any table that path does not take as it is, line by line here.
    """
    p = Path(path)
    streamed = _streamed_table(p, required, optional_groups, gap_group, allow_extra, what)
    if streamed is not None:
        return streamed
    findings: list[dict[str, str]] = []
    lines = read_text_lines(p, findings)
    found = first_content_line(lines)
    if found is None:
        raise ImubenchError(f"expected a {what} header line {','.join(required)}, the file is empty", source=p)
    header_idx, header_text = found
    meta = _meta_of(lines[:header_idx])
    header, extra = _checked_header(p, header_text, header_idx, required, optional_groups, allow_extra, what)
    gap_cols = [header.index(c) for c in gap_group]
    n = len(header)
    last_data = max((i for i, t in enumerate(lines) if t.strip()), default=header_idx)
    fast = _numeric_block(lines, header_idx + 1, last_data + 1, n)
    if fast is not None:  # every row n finite numbers: parsed at once (the row-by-row loop below names what is wrong)
        data, row_idx = fast
        if findings:
            meta["findings"] = findings
        return Table(path=p, columns={name: data[:, j] for j, name in enumerate(header)}, lines=row_idx + 1, meta=meta,
                     extra=extra, gap_rows=np.zeros(len(data), dtype=bool))
    rows: list[list[float]] = []
    row_lines: list[int] = []
    gaps: list[bool] = []
    for i in range(header_idx + 1, last_data + 1):
        text = lines[i]
        line = i + 1
        if not text.strip():
            raise ImubenchError("blank line inside the data: expected a row of numbers", source=p, line=line)
        if text.lstrip().startswith("#"):
            continue
        cells = text.split(",")
        if len(cells) != n:
            raise ImubenchError(
                f"expected {n} cells as in the header ({header_text.strip()}), got {len(cells)}", source=p, line=line
            )
        empty = [not c.strip() for c in cells]
        is_gap = bool(gap_cols) and all(empty[j] for j in gap_cols)
        values = []
        for j, cell in enumerate(cells):
            if is_gap and j in gap_cols:
                values.append(math.nan)
            else:
                values.append(parse_number(cell, path=p, line=line, column=header[j]))
        rows.append(values)
        row_lines.append(line)
        gaps.append(is_gap)
    if not rows:
        raise ImubenchError(f"expected at least one data row after the header of this {what}", source=p)
    data = np.array(rows, dtype=float)
    if findings:
        meta["findings"] = findings
    return Table(
        path=p,
        columns={name: data[:, j] for j, name in enumerate(header)},
        lines=np.array(row_lines, dtype=np.int64),
        meta=meta,
        extra=extra,
        gap_rows=np.array(gaps, dtype=bool),
    )


def _meta_of(lines: Sequence[str]) -> dict[str, Any]:
    """The ``# key: value`` comment lines above a header."""
    meta: dict[str, Any] = {}
    for text in lines:
        body = text.lstrip()[1:].strip() if text.lstrip().startswith("#") else ""
        if ":" in body:
            key, value = body.split(":", 1)
            meta[key.strip()] = value.strip()
    return meta


def _checked_header(p: Path, header_text: str, header_idx: int, required: Sequence[str], optional_groups: Sequence[Sequence[str]],
                    allow_extra: bool, what: str) -> tuple[list[str], list[str]]:
    """The column names of a header line and the unknown ones, or the error that says what is wrong with it."""
    header = [h.strip() for h in header_text.split(",")]
    expected = ",".join(required)
    missing = [c for c in required if c not in header]
    if missing:
        raise ImubenchError(
            f"expected a {what} header with columns {expected}, missing {','.join(missing)}",
            source=p,
            line=header_idx + 1,
        )
    if len(set(header)) != len(header) or "" in header:
        raise ImubenchError(f"expected unique, non-empty column names, got {header_text!r}", source=p, line=header_idx + 1)
    known = set(required)
    for group in optional_groups:
        present = [c for c in group if c in header]
        if present and len(present) != len(group):
            raise ImubenchError(
                f"columns {','.join(group)} go together: found only {','.join(present)}", source=p, line=header_idx + 1
            )
        known.update(group)
    extra = [c for c in header if c not in known]
    if extra and not allow_extra:
        raise ImubenchError(
            f"unknown column(s) {','.join(extra)}: expected {expected}"
            + "".join(f" [,{','.join(g)}]" for g in optional_groups),
            source=p,
            line=header_idx + 1,
        )
    return header, extra


#: Tables longer than this are parsed as they are read (pyarrow's CSV reader, in blocks), never held as text.
STREAM_BYTES = 4 << 20


def _streamed_table(p: Path, required: Sequence[str], optional_groups: Sequence[Sequence[str]], gap_group: Sequence[str],
                    allow_extra: bool, what: str) -> Table | None:
    """A long table (over :data:`STREAM_BYTES`) parsed a block of rows at a time into its columns, as
    :func:`read_table` parses it; None for a short one, or for any table this path does not take as it
    is (comment or blank lines among the rows, a cell that is not a finite number, an unfinished last
    line, other line ends), which :func:`read_table`'s row-by-row parser then reads or names."""
    p = regular_file(p)
    try:
        size = p.stat().st_size
        if size <= STREAM_BYTES:
            return None
        with open(p, "rb") as fh:
            head = fh.read(1 << 20)
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) != b"\n":
                return None
    except OSError:
        return None
    raw_lines = head.split(b"\n")[:-1]  # whole lines only
    try:
        lines = [line.decode("utf-8-sig" if i == 0 else "utf-8") for i, line in enumerate(raw_lines)]
    except UnicodeDecodeError:
        return None
    found = first_content_line(lines)
    if found is None or any(len(t.splitlines()) > 1 for t in lines):
        return None
    header_idx, header_text = found
    header, extra = _checked_header(p, header_text, header_idx, required, optional_groups, allow_extra, what)
    offset = sum(len(line) + 1 for line in raw_lines[: header_idx + 1])
    import pyarrow as pa
    import pyarrow.csv as pcsv

    rows = count_newlines(p, offset)
    columns = {name: np.empty(rows) for name in header}
    nulls = {name: np.zeros(rows, dtype=bool) for name in gap_group}
    filled = 0
    try:
        with pa.OSFile(str(p)) as source:
            source.seek(offset)
            reader = pcsv.open_csv(source, read_options=pcsv.ReadOptions(column_names=header, block_size=8 << 20, use_threads=False),
                                   parse_options=pcsv.ParseOptions(quote_char=False, escape_char=False, newlines_in_values=False,
                                                                   ignore_empty_lines=False),
                                   convert_options=pcsv.ConvertOptions(column_types={h: pa.float64() for h in header},
                                                                       null_values=[""] if gap_group else [], strings_can_be_null=False))
            for batch in reader:
                n = batch.num_rows
                if filled + n > rows:
                    return None
                for name in header:
                    values, null = arrow_values(batch.column(name), np.float64, n)
                    if null is not None:
                        if name not in nulls:
                            return None
                        nulls[name][filled : filled + n] = null
                    columns[name][filled : filled + n] = values
                filled += n
    except (pa.ArrowInvalid, OSError):
        return None
    finally:
        pa.default_memory_pool().release_unused()  # the parser's blocks, which its allocator would keep
    if filled != rows or not filled:
        return None
    gaps = np.zeros(rows, dtype=bool)
    if gap_group:
        gaps = nulls[gap_group[0]]
        if any((nulls[c] != gaps).any() for c in gap_group[1:]):
            return None  # a gap cell alone: the row-by-row parser names it
        for c in gap_group:
            columns[c][gaps] = np.nan
    for name, values in columns.items():
        finite = np.isfinite(values)
        if not (finite | gaps).all() if name in gap_group else not finite.all():
            return None
    return Table(path=p, columns=columns, lines=np.arange(rows, dtype=np.int64) + header_idx + 2, meta=_meta_of(lines[:header_idx]),
                 extra=extra, gap_rows=gaps)


def count_newlines(p: Path, offset: int = 0) -> int:
    """The line ends in ``p`` from byte ``offset`` on, read in blocks."""
    count = 0
    with open(p, "rb") as fh:
        fh.seek(offset)
        while block := fh.read(8 << 20):
            count += block.count(b"\n")
    return count


def arrow_values(column: Any, dtype: type, n: int) -> tuple[NDArray, NDArray[np.bool_] | None]:
    """The first ``n`` values of a numeric pyarrow column (an array, or a chunked one) as a numpy view of its
    buffer (``to_numpy`` would import pandas), and where it is null (None where nothing is: a null slot's
    value in the buffer is meaningless)."""
    arr = column.combine_chunks() if hasattr(column, "combine_chunks") else column
    values = np.frombuffer(arr.buffers()[1], dtype=dtype)[arr.offset : arr.offset + n]
    if not arr.null_count:
        return values, None
    valid = np.unpackbits(np.frombuffer(arr.buffers()[0], dtype=np.uint8), bitorder="little")[arr.offset : arr.offset + n]
    return values, valid == 0


def _numeric_block(lines: Sequence[str], start: int, stop: int, n: int) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """``lines[start:stop]`` as an (N, n) array of finite numbers (``#`` comment lines skipped) and the row
    indices, parsed in one call with :func:`float`'s syntax; None if any line is blank, has another cell
    count, an empty cell, or a cell that is not a finite number (the caller's row loop then says which)."""
    rows = [i for i in range(start, stop) if not lines[i].lstrip().startswith("#")]
    if not rows:
        return None
    text = [lines[i] for i in rows]
    if any(t.count(",") != n - 1 for t in text):
        return None
    try:
        data = np.array(",".join(text).split(","), dtype=float).reshape(len(rows), n)
    except ValueError:  # an empty cell (a blank line too), or text
        return None
    if not np.isfinite(data).all():
        return None
    return data, np.array(rows, dtype=np.int64)


def numeric_rows(lines: Sequence[str], n: int, *, empty_ok: Sequence[bool]) -> NDArray[np.float64] | None:
    """``lines``, each ``n`` comma-separated numbers, as an (N, n) array parsed at once by pyarrow's CSV reader
    (correctly rounded, as :func:`float`); an empty cell is NaN where ``empty_ok[j]``. None if any line is not
    such a row (another cell count, text, an empty cell elsewhere, quotes): the caller's row-by-row parser
    then names the line. For long tables; pyarrow takes 0.2 s to import."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    if not lines:
        return None
    names = [f"c{j}" for j in range(n)]
    try:
        body = ("\n".join(lines) + "\n").encode("ascii")
        table = pcsv.read_csv(pa.py_buffer(body), read_options=pcsv.ReadOptions(column_names=names),
                              parse_options=pcsv.ParseOptions(quote_char=False, escape_char=False, ignore_empty_lines=False),
                              convert_options=pcsv.ConvertOptions(column_types={c: pa.float64() for c in names}, null_values=[""],
                                                                  strings_can_be_null=False))
    except (pa.ArrowInvalid, UnicodeEncodeError):
        return None
    if table.num_rows != len(lines):
        return None
    out = np.empty((len(lines), n))
    for j, c in enumerate(names):
        values, null = arrow_values(table.column(c), np.float64, len(lines))
        if null is not None:
            if not empty_ok[j]:
                return None
            values = np.where(null, np.nan, values)
        out[:, j] = values
    if not np.isfinite(out[:, [j for j in range(n) if not empty_ok[j]]]).all() or np.isinf(out).any():
        return None
    return out


@contextmanager
def at_lines(path: str | os.PathLike[str], lines: NDArray[np.int64]) -> Iterator[None]:
    """Re-raise a series' ``sample k`` error as ``line lines[k]`` of ``path``."""
    try:
        yield
    except ImubenchError as err:
        line = int(lines[err.sample]) if err.sample is not None and 0 <= err.sample < len(lines) else None
        raise err.located(source=path, line=line) from None
