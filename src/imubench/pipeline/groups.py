"""The group a result row belongs to: what a batch's summary and ``imubench compare`` average over."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def group_of(row: dict[str, Any]) -> str:
    """The group a result row is summarised in: its recording (a folder's or file's name, or a table's
    reference file), or its simulated trial."""
    rec = row.get("recording")
    if isinstance(rec, str) and rec:  # (a table's empty cell is NaN)
        if rec.startswith("{"):
            from imubench.io import split_stream

            return Path(split_stream(json.loads(rec)["reference"])[0]).name
        return Path(rec).name
    return f"trial {row['trial']}"
