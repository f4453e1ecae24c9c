"""The truth of a synthetic recording: ``truth.json`` (alignment, clocks, field, settings) and ``truth.h5``.

``truth.h5`` holds the 1 kHz truth as float64 datasets (SI units, quaternions [w, x, y, z]):
``t_s``, ``q_world_lframe_wxyz``, ``sites/<site>/{gyr_rad_s, acc_m_s2, mag_uT,
q_world_site_wxyz, pos_m}`` (site signals in the site's axes, which are the L-frame's) and
``markers_m/<marker>``. Written without HDF5 timestamps, so the same simulation gives the
same bytes. The JSON layout is in docs/formats.md.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.io.files import new_path, read_json, regular_file

TRUTH_SCHEMA = "imubench-truth"
TRUTH_SCHEMA_VERSION = 1
TRUTH_FILE = "truth.json"
ARRAYS_FILE = "truth.h5"


def _truth_json(path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    return p / TRUTH_FILE if p.is_dir() else p


def read_truth(path: str | os.PathLike[str]) -> dict[str, Any]:
    """``truth.json`` of a simulated recording folder (or the file itself), checked."""
    p = _truth_json(path)
    doc = read_json(p, "truth file")
    if not isinstance(doc, dict) or doc.get("schema") != TRUTH_SCHEMA or doc.get("schema_version") != TRUTH_SCHEMA_VERSION:
        raise ImubenchError(f"expected a truth file with schema {TRUTH_SCHEMA!r} version {TRUTH_SCHEMA_VERSION}", source=p)
    devices = doc.get("devices")
    if not isinstance(devices, dict):
        raise ImubenchError("expected \"devices\": an object", source=p)
    for name, dev in devices.items():
        for key in ("q_world_wxyz", "q_body_wxyz", "offset_s", "drift_ppm"):
            if not isinstance(dev, dict) or key not in dev:
                raise ImubenchError(f"devices.{name} has no {key}", source=p)
        for key in ("offset_s", "drift_ppm"):
            if not _finite_number(dev[key]):
                raise ImubenchError(f"devices.{name}.{key}: expected a finite number, got {dev[key]!r}", source=p)
        for key in ("q_world_wxyz", "q_body_wxyz"):
            q = dev[key]
            if not (isinstance(q, list) and len(q) == 4 and all(_finite_number(v) for v in q)) or not 0.5 < sum(v * v for v in q) < 2:
                raise ImubenchError(f"devices.{name}.{key}: expected a unit quaternion [w, x, y, z] of 4 numbers, got {q!r}", source=p)
    frames = doc.get("earth_frames_wxyz", {})
    if not isinstance(frames, dict):
        raise ImubenchError(f"earth_frames_wxyz: expected an object of quaternions by convention, got {frames!r}", source=p)
    for name, q in frames.items():
        if not (isinstance(q, list) and len(q) == 4 and all(_finite_number(v) for v in q)) or not 0.5 < sum(v * v for v in q) < 2:
            raise ImubenchError(f"earth_frames_wxyz.{name}: expected a unit quaternion [w, x, y, z] of 4 numbers, got {q!r}", source=p)
    return doc


def _finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@contextmanager
def truth_arrays_writer(path: str | os.PathLike[str], n: int, *, overwrite: bool = False) -> Iterator[Callable[[int, Mapping[str, np.ndarray]], None]]:
    """Write ``path`` a stretch at a time: yields ``write(i0, arrays)``, which puts ``arrays`` (HDF5 path ->
    array of rows ``i0 ..``) into datasets of ``n`` rows, made on their first stretch. The file
    appears at ``path`` only when the block ends without an error, with every row written."""
    import h5py

    with new_path(path, overwrite=overwrite) as tmp, h5py.File(tmp, "w", track_order=True) as f:
        f.attrs["schema"] = TRUTH_SCHEMA
        f.attrs["description"] = "imubench virtual-lab truth: SI units; quaternions [w, x, y, z]; site signals in L-frame axes"
        rows: dict[str, int] = {}

        def write(i0: int, arrays: Mapping[str, np.ndarray]) -> None:
            for name, data in arrays.items():
                if name not in rows:
                    group, _, leaf = name.rpartition("/")
                    parent = f.require_group(group) if group else f
                    parent.create_dataset(leaf, shape=(n, *data.shape[1:]), dtype=data.dtype, track_times=False)
                    rows[name] = 0
                if i0 > rows[name]:
                    raise ImubenchError(f"{name}: rows {rows[name]}-{i0 - 1} of the truth were never written", source=path)
                f[name][i0 : i0 + len(data)] = data
                rows[name] = max(rows[name], i0 + len(data))

        yield write
        short = {name: r for name, r in rows.items() if r != n}
        if short:
            raise ImubenchError(f"the truth ended early: {short} of {n} rows written", source=path)


def write_truth_arrays(arrays: Mapping[str, np.ndarray], path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``arrays`` (HDF5 path -> array, all of one length) to ``path``."""
    n = len(next(iter(arrays.values())))
    with truth_arrays_writer(path, n, overwrite=overwrite) as write:
        write(0, arrays)


def read_truth_arrays(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The 1 kHz truth arrays of a recording folder (or of its truth file's folder), by HDF5 path."""
    import h5py

    p = regular_file(_truth_json(path).with_name(ARRAYS_FILE))
    out: dict[str, np.ndarray] = {}
    try:
        with h5py.File(p, "r") as f:
            f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    except OSError as err:
        raise ImubenchError(f"not a readable truth HDF5 file: {err}", source=p) from None
    return out
