"""Machine-readable results: JSON files that are never silently replaced."""

from __future__ import annotations

import json
import os
from typing import Any

from imubench.io._text import new_text_file


def write_json(result: dict[str, Any], path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``result`` as indented JSON (NaN written as null)."""
    with new_text_file(path, overwrite=overwrite) as fh:
        json.dump(_nan_to_none(result), fh, indent=2, allow_nan=False)
        fh.write("\n")


def _nan_to_none(value: Any) -> Any:
    if isinstance(value, float) and value != value:
        return None
    if isinstance(value, dict):
        return {k: _nan_to_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_nan_to_none(v) for v in value]
    return value
