"""Result files (JSON, text, CSV tables, figures): written whole or not at all, never silently replaced.

Each writer refuses an existing file unless ``overwrite``, and writes through a temporary file
that is moved into place when it is complete, so a failed or killed write leaves no partial
result behind.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.io.files import check_new_file, check_new_folder, new_folder, new_path, new_text_file, read_bytes

__all__ = ["check_new_file", "check_new_folder", "json_text", "new_file", "new_folder", "read_columns", "write_columns", "write_csv",
           "write_json", "write_text"]


def json_text(result: dict[str, Any]) -> str:
    """``result`` as indented JSON text (NaN as null), as :func:`write_json` writes it."""
    return json.dumps(_nan_to_none(result), indent=2, allow_nan=False)


def write_json(result: dict[str, Any], path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``result`` as indented JSON (NaN written as null)."""
    with new_text_file(path, overwrite=overwrite) as fh:
        fh.write(json_text(result) + "\n")


def write_text(text: str, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``text`` as a UTF-8 file with ``\\n`` line endings (Markdown, reports)."""
    with new_text_file(path, overwrite=overwrite) as fh:
        fh.write(text)


def write_csv(rows: Iterable[Sequence[object]], path: str | os.PathLike[str], *, header: Sequence[str], overwrite: bool = False) -> None:
    """Write a CSV table: ``header``, then one line per row (cells as ``str()`` gives them)."""
    with new_text_file(path, overwrite=overwrite) as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)


def write_columns(columns: dict[str, Any], path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write a table given as equal-length columns: CSV (NaN as an empty cell) or Parquet, by the suffix."""
    import pandas as pd

    p = Path(path)
    if p.suffix.lower() not in (".csv", ".parquet"):
        raise ImubenchError(f"expected a .csv or .parquet file name, got {p.name}", source=p)
    table = pd.DataFrame(columns)
    with new_file(p, overwrite=overwrite) as tmp:
        if p.suffix.lower() == ".csv":
            table.to_csv(tmp, index=False, na_rep="", float_format="%.9g")
        else:
            table.to_parquet(tmp, index=False)


def read_columns(path: str | os.PathLike[str], required: Sequence[str], what: str = "table") -> dict[str, Any]:
    """A table that :func:`write_columns` wrote (CSV or Parquet, by the suffix) as columns (numpy arrays; an empty
    CSV cell is NaN); the ``required`` columns must be there."""
    import pandas as pd

    p = Path(path)
    if p.suffix.lower() not in (".csv", ".parquet"):
        raise ImubenchError(f"expected a {what} as a .csv or .parquet file, got {p.name}", source=p)
    raw = read_bytes(p)
    try:
        table = pd.read_csv(io.BytesIO(raw)) if p.suffix.lower() == ".csv" else pd.read_parquet(io.BytesIO(raw))
    except Exception as err:  # noqa: BLE001 - every way a table fails to parse is one project error
        raise ImubenchError(f"not a readable {what}: {type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}", source=p) from None
    missing = [c for c in required if c not in table.columns]
    if missing:
        raise ImubenchError(f"not a {what}: expected the columns {list(required)}, missing {missing}", source=p, line=1)
    return {c: table[c].to_numpy() for c in table.columns}


@contextmanager
def new_file(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[Path]:
    """A temporary path for a writer that takes a file name (matplotlib's ``savefig``, ...); it is
    moved to ``path`` when the block completes (the suffix is kept, for writers that read it)."""
    with new_path(path, overwrite=overwrite) as tmp:
        yield tmp


def _nan_to_none(value: Any) -> Any:
    if isinstance(value, float) and value != value:
        return None
    if isinstance(value, dict):
        return {k: _nan_to_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_nan_to_none(v) for v in value]
    return value
