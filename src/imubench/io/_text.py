"""Shared text-file machinery: reading lines, parsing numeric tables, writing new files.

Every error names the file and the 1-based line, and says what was expected.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.errors import ImubenchError


_KINDS = {stat.S_ISDIR: "a folder", stat.S_ISFIFO: "a named pipe", stat.S_ISCHR: "a character device",
          stat.S_ISBLK: "a block device", stat.S_ISSOCK: "a socket"}


def regular_file(path: str | os.PathLike[str]) -> Path:
    """``path`` if it is a regular file (a symlink to one is fine); else the project error.

    Checked before anything opens the file, so a named pipe or a device never blocks a reader.
    """
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise ImubenchError("no such file", source=p) from None
    except (OSError, ValueError) as err:
        raise ImubenchError(f"cannot read the file: {getattr(err, 'strerror', None) or err}", source=p) from None
    if not stat.S_ISREG(mode):
        kind = next((name for test, name in _KINDS.items() if test(mode)), "not a regular file")
        raise ImubenchError(f"expected a regular file, found {kind}", source=p)
    return p


def read_bytes(path: str | os.PathLike[str]) -> bytes:
    """The bytes of a regular file, or the project error naming it."""
    p = regular_file(path)
    try:
        return p.read_bytes()
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=p) from None


def _sha256(p: Path) -> str:
    import hashlib

    digest = hashlib.sha256()
    try:
        with open(p, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=p) from None
    return digest.hexdigest()


def describe_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """``path``, its size in bytes and its SHA-256 digest (hex), for a result's provenance. A folder (a ROS 2
    bag, a EuRoC dataset) is described by the total size of its files and the SHA-256 of the lines
    ``<digest>  <relative path>`` of every file in it, in path order (``sha256sum``'s layout)."""
    import hashlib

    p = Path(path)
    if p.is_dir():
        files = sorted(f for f in p.rglob("*") if f.is_file())
        listing = "".join(f"{_sha256(f)}  {f.relative_to(p).as_posix()}\n" for f in files)
        return {"path": str(p), "bytes": sum(f.stat().st_size for f in files), "files": len(files),
                "sha256": hashlib.sha256(listing.encode()).hexdigest()}
    p = regular_file(path)
    return {"path": str(p), "bytes": p.stat().st_size, "sha256": _sha256(p)}


class _DuplicateKey(ValueError):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's pairs as a dict, refusing a key given twice (json keeps the last one silently)."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def read_json(path: str | os.PathLike[str], what: str = "JSON file") -> object:
    """A parsed JSON document; every way a file can fail to be JSON is the project error."""
    p = Path(path)
    raw = read_bytes(p)
    try:
        return json.loads(raw.decode("utf-8-sig"), object_pairs_hook=_unique_keys)
    except _DuplicateKey as err:
        text, quoted = raw.decode("utf-8-sig"), json.dumps(err.key)
        second = text.find(quoted, text.find(quoted) + 1)  # the line of the second one, where the text has it verbatim
        raise ImubenchError(f"not a readable {what}: the key {err.key!r} is given twice in one object (which one is meant?)",
                            source=p, line=text.count("\n", 0, second) + 1 if second >= 0 else None) from None
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ImubenchError(f"not a readable {what}: expected UTF-8 text, found an undecodable byte", source=p, line=line) from None
    except json.JSONDecodeError as err:
        raise ImubenchError(f"not a readable {what}: {err.msg} (column {err.colno})", source=p, line=err.lineno) from None
    except RecursionError:
        raise ImubenchError(f"not a readable {what}: nested too deeply", source=p) from None
    except ValueError as err:  # e.g. an integer with more digits than Python converts
        raise ImubenchError(f"not a readable {what}: {err}", source=p) from None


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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def _writable_folder(p: Path) -> None:
    if not p.parent.is_dir():
        raise ImubenchError(f"the folder {p.parent} does not exist", source=p)
    if not os.access(p.parent, os.W_OK | os.X_OK):
        raise ImubenchError(f"cannot write into the folder {p.parent}", source=p)


def check_new_file(path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Check, before any work, that :func:`new_path` will be able to write ``path``."""
    p = Path(path)
    if p.is_dir():
        raise ImubenchError("expected a file name, found a folder", source=p)
    if (p.exists() or p.is_symlink()) and not overwrite:
        raise ImubenchError("the file exists; refusing to overwrite it (pass overwrite=True, or --force)", source=p)
    _writable_folder(p)
    return p


@contextmanager
def new_path(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[Path]:
    """A temporary path to write a file that must not exist yet (unless ``overwrite``).

    Nothing a user recorded is replaced without asking: an existing file raises
    :class:`ImubenchError`. The caller writes to the yielded temporary path, a new file with a
    unique name in the target's folder (``tempfile.mkstemp``: created exclusively, so a planted
    symlink is never followed), which is renamed into place when the block completes; a
    failed or killed write leaves no partial file under the target's name.
    """
    p = check_new_file(path, overwrite=overwrite)
    # the suffix is kept: some writers (ezc3d) insist on it
    fd, name = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".part{p.suffix}", dir=p.parent)
    os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes it 0600; the result gets the usual permissions
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        if not overwrite and (p.exists() or p.is_symlink()):
            raise ImubenchError("the file appeared while it was being written; refusing to overwrite it", source=p)
        os.replace(tmp, p)
    finally:
        if tmp.exists() or tmp.is_symlink():
            tmp.unlink()


def check_new_folder(path: str | os.PathLike[str], *, overwrite: bool = False, marker: str | None = None) -> Path:
    """Check, before any work, that :func:`new_folder` may write the folder ``path``.

    An existing non-empty folder needs ``overwrite``, and is replaced only if it holds
    ``marker`` (the file that says it is this kind of imubench output): ``--force`` never
    deletes a folder of someone else's files.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ImubenchError("expected a folder, found a file", source=p)
    if p.is_dir() and any(p.iterdir()):
        if not overwrite:
            raise ImubenchError("the folder exists and is not empty; refusing to overwrite it (pass --force)", source=p)
        if marker is not None and not (p / marker).is_file():
            raise ImubenchError(
                f"the folder is not empty and holds no {marker}: it is not an imubench output of this kind, so it is not"
                " replaced even with --force; choose another folder",
                source=p,
            )
    parent = p.absolute().parent
    existing = next(a for a in (parent, *parent.parents) if a.exists())  # missing parents are created
    if not existing.is_dir():
        raise ImubenchError(f"{existing} is a file, not a folder", source=p)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ImubenchError(f"cannot write into the folder {existing}", source=p)
    return p


@contextmanager
def new_folder(path: str | os.PathLike[str], *, overwrite: bool = False, marker: str | None = None) -> Iterator[Path]:
    """A fresh temporary folder for a multi-file output, swapped in for ``path`` when complete.

    The files are written into a unique hidden folder beside ``path``; when the block
    completes, the old folder (if ``overwrite`` allowed one, see :func:`check_new_folder`)
    is renamed aside, the new one renamed into place, and the old one deleted. A failed or
    killed run leaves the old complete folder (or nothing), never a mix of old and new files.
    """
    p = check_new_folder(path, overwrite=overwrite, marker=marker)
    parent = p.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".part", dir=parent))
    os.chmod(tmp, 0o777 & ~_UMASK)
    try:
        yield tmp
        old = None
        if p.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".old", dir=parent))
            os.replace(p, old / p.name)
        os.replace(tmp, p)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


@contextmanager
def new_text_file(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[IO[str]]:
    """:func:`new_path`, opened as UTF-8 text with ``\\n`` line endings."""
    with new_path(path, overwrite=overwrite) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        yield fh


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
            raise ImubenchError("the file exists; refusing to overwrite it (pass overwrite=True, or --force)", source=self.path) from None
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


#: Rows from which a table is written by two processes (below, a process costs more than it saves).
PARALLEL_ROWS = 200_000


def worth_forking(rows: int) -> bool:
    """Whether writing ``rows`` rows is worth a second process (:func:`in_child`), and one can be forked here."""
    return rows >= PARALLEL_ROWS and can_fork()


def can_fork() -> bool:
    """Whether :func:`in_child` may fork here: the platform forks, and this process runs no other Python
    thread (a fork copies only the calling thread, and a lock another one holds would stay held in the child)."""
    import multiprocessing
    import threading

    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


def in_child(job: Callable[[], None], *, what: str) -> Callable[[], None]:
    """Start ``job()`` in a forked process and return what waits for it and raises its error here (an
    :class:`ImubenchError` as it was, anything else as one naming ``what``). Formatting text holds the GIL,
    so a thread would not help; the child shares the parent's arrays (copy on write) and leaves by
    ``os._exit``, flushing nothing of the parent's."""
    import multiprocessing

    receive, send = multiprocessing.get_context("fork").Pipe(duplex=False)
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child (its work and its errors are checked in the parent)
        code = 0
        try:
            job()
            send.send(None)
        except BaseException as err:  # noqa: BLE001 - everything goes back to the parent
            send.send(err if isinstance(err, ImubenchError) else ImubenchError(f"{what}: {type(err).__name__}: {err}"))
            code = 1
        finally:
            os._exit(code)
    send.close()

    def wait() -> None:
        try:
            error = receive.recv()
        except EOFError:
            error = ImubenchError(f"{what}: the process ended without a word")
        finally:
            receive.close()
        _, status = os.waitpid(pid, 0)
        if error is not None:
            raise error
        if status != 0:
            raise ImubenchError(f"{what}: the process failed (status {status})")

    return wait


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


