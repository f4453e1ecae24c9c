"""BROAD HDF5 trials (Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021; CC BY 4.0).

Datasets, one row per sample on one time base (``sampling_rate`` attribute, Hz):
``imu_gyr`` rad/s, ``imu_acc`` m/s^2, ``imu_mag`` microtesla (IMU sensor frame),
``opt_quat`` the optical ``q_enu_imu`` (scalar first; NaN rows where the markers were not
seen), ``opt_pos`` metres (the optical stream's ``positions_m``), ``movement`` bool. Read as two streams on clock ``broad``:
``imu`` (an ``ImuSeries``) and ``optical`` (an ``AttitudeSeries`` with its NaN rows as
gaps and ``movement`` as a mask), with ``t = k / sampling_rate`` seconds.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, Recording
from imubench.io.files import new_path
from imubench.io.format import Format, by_head

NAME = "broad-hdf5"
MAGIC = b"\x89HDF\r\n\x1a\n"
ATTRIBUTION = (
    "BROAD dataset: D. Laidig, M. Caruso, A. Cereatti, T. Seel, 'BROAD - A Benchmark for Robust Inertial "
    "Orientation Estimation', Data 6(7):72, 2021, doi:10.3390/data6070072, licensed CC BY 4.0"
)
PARENT = "enu"
CHILD = "imu_sensor"

#: How early BROAD's optical stream is against its IMU, seconds: half a 120 Hz mocap frame. The files'
#: optical attitude is a SLERP up-sampling of 120 Hz frames, synchronised by qmt's ``syncOptImu``, whose
#: optical rate is a backward difference stored at the later sample (it lags half a frame); run on the
#: recovered 120 Hz frames it reproduces the files' synchronisation to 3 us, and with a central
#: difference it moves by 1 / (2 x 120 Hz). The physics clock finds -4.0 to -4.2 ms on every shipped
#: trial (docs/sync.md). A reference delay of ``broad`` (:data:`OPTICAL_DELAY_S`) adds it to the optical stamps.
OPTICAL_DELAY_S = 1.0 / 240.0
CLOCK_FINDING = {
    "check": "reference_clock",
    "streams": ("optical",),
    "message": (f"BROAD's optical stream is synchronised {OPTICAL_DELAY_S * 1e3:.2f} ms (1/240 s) early against its gyro (its "
                "authors' backward-difference optical rate lags half a 120 Hz frame): the dataset's own alignment puts the "
                "reference that much early; the reference delay broad corrects it (docs/sync.md)"),
}


def sniff_bytes(head: bytes) -> bool:
    return head.startswith(MAGIC)


#: The datasets that hold physical values (a float type: an integer one holds raw counts, not the units).
PHYSICAL = {"imu_gyr": "rad/s", "imu_acc": "m/s^2", "imu_mag": "microtesla", "opt_quat": "a unit quaternion", "opt_pos": "metres"}


def _dataset(f, name: str, shape_tail: tuple[int, ...], p: Path) -> np.ndarray:
    if name not in f:
        raise ImubenchError(f"expected a dataset {name!r} (a BROAD trial has imu_gyr, imu_acc, imu_mag, opt_quat, movement)", source=p)
    try:
        arr = np.asarray(f[name][()])
    except (OSError, TypeError, ValueError) as err:
        raise ImubenchError(f"dataset {name!r} cannot be read: {err}", source=p) from None
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        raise ImubenchError(f"dataset {name!r}: expected shape {('N', *shape_tail)}, got {arr.shape}", source=p)
    if name in PHYSICAL and arr.dtype.kind != "f":
        raise ImubenchError(f"dataset {name!r}: expected floating-point values in {PHYSICAL[name]}, got {arr.dtype} (raw sensor counts? "
                            "convert them to the unit first)", source=p)
    return arr


#: The sampling rates a BROAD file may declare, Hz (an IMU logs between these).
MIN_RATE_HZ, MAX_RATE_HZ = 1.0, 100_000.0


def read(path: str | os.PathLike[str]) -> Recording:
    """Streams ``imu`` and ``optical``; the attribution is in ``metadata['attribution']``."""
    import h5py

    p = Path(path)
    try:
        f = h5py.File(p, "r")
    except OSError as err:
        raise ImubenchError(f"not a readable HDF5 file: {err}", source=p) from None
    with f:
        try:
            rate = float(f.attrs["sampling_rate"])
        except (KeyError, TypeError, ValueError, OSError):
            raise ImubenchError("expected a numeric 'sampling_rate' attribute (Hz)", source=p) from None
        if not MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
            raise ImubenchError(f"expected a sampling_rate in Hz between {MIN_RATE_HZ:g} and {MAX_RATE_HZ:g}, got {rate:g}", source=p)
        gyr = _dataset(f, "imu_gyr", (3,), p).astype(float)
        acc = _dataset(f, "imu_acc", (3,), p).astype(float)
        mag = _dataset(f, "imu_mag", (3,), p).astype(float) if "imu_mag" in f else None
        quat = _dataset(f, "opt_quat", (4,), p).astype(float)
        movement = _dataset(f, "movement", (), p).astype(bool) if "movement" in f else None
        pos = _dataset(f, "opt_pos", (3,), p).astype(float) if "opt_pos" in f else None
    n = len(gyr)
    for name, arr in (("imu_acc", acc), ("imu_mag", mag), ("opt_quat", quat), ("movement", movement), ("opt_pos", pos)):
        if arr is not None and len(arr) != n:
            raise ImubenchError(f"dataset {name!r} has {len(arr)} rows, imu_gyr has {n}: expected one time base", source=p)
    t = np.arange(n) / rate
    imu = ImuSeries(t, gyr, acc, mag, frame=CHILD, source=str(p), clock="broad")
    seen = np.isfinite(quat).all(axis=1)
    partial = np.isnan(quat).any(axis=1) & ~np.isnan(quat).all(axis=1)
    if partial.any() or np.isinf(quat).any():
        bad = int(np.argmax(partial | np.isinf(quat).any(axis=1)))
        raise ImubenchError("opt_quat row is partly missing: expected 4 numbers or 4 NaN", source=p, sample=bad)
    if not seen.any():
        raise ImubenchError("opt_quat has no valid row", source=p)
    masks = {"movement": movement[seen]} if movement is not None else {}
    optical = AttitudeSeries(
        t[seen], quat[seen], parent=PARENT, child=CHILD, source=str(p), clock="broad", gap_t_s=t[~seen], masks=masks,
        positions_m=None if pos is None else np.where(np.isinf(pos), np.nan, pos)[seen],
    )
    meta = {"rate_hz": rate, "attribution": ATTRIBUTION, "findings": [CLOCK_FINDING]}
    return Recording({"imu": imu, "optical": optical}, metadata=meta, source=str(p))


def write(
    imu: ImuSeries,
    optical: AttitudeSeries,
    path: str | os.PathLike[str],
    *,
    rate_hz: float | None = None,
    overwrite: bool = False,
) -> None:
    """Write a BROAD-layout HDF5 file: ``optical`` on the IMU's time base (gaps as NaN rows).

    ``imu`` must be regularly sampled from t = 0; every ``optical`` sample and gap must fall
    on one of its timestamps. ``movement`` is the ``optical`` mask of that name (all false
    where absent or at a gap); ``opt_pos`` is ``optical.positions_m`` (NaN where it has none).
    """
    import h5py

    rate = rate_hz or 1.0 / float(np.median(np.diff(imu.t_s)))
    k = imu.t_s * rate
    if np.abs(k - np.arange(len(imu))).max() > 1e-6:
        raise ImubenchError(f"BROAD files need IMU samples at k / {rate:g} s from t = 0", source=imu.source)
    idx = np.round(optical.t_s * rate).astype(int)
    if np.abs(optical.t_s * rate - idx).max() > 1e-6 or idx.min() < 0 or idx.max() >= len(imu):
        raise ImubenchError("every optical sample must fall on an IMU timestamp", source=optical.source)
    quat = np.full((len(imu), 4), np.nan)
    quat[idx] = optical.q_wxyz
    movement = np.zeros(len(imu), dtype=bool)
    if "movement" in optical.masks:
        movement[idx] = optical.masks["movement"]
    with new_path(path, overwrite=overwrite) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["sampling_rate"] = rate
            f["imu_gyr"] = imu.gyr_rad_s
            f["imu_acc"] = imu.acc_m_s2
            if imu.mag_uT is not None:
                f["imu_mag"] = imu.mag_uT
            f["opt_quat"] = quat
            pos = np.full((len(imu), 3), np.nan)
            if optical.positions_m is not None:
                pos[idx] = optical.positions_m
            f["opt_pos"] = pos
            f["movement"] = movement


#: This format in :data:`imubench.io.FORMATS`.
FORMAT = Format(name=NAME,
                read=read,
                text=False,
                detect=by_head(sniff_bytes),
                write=None,
                series_type=None,
                suffixes=(".hdf5", ".h5"),
                describes="a BROAD HDF5 file",
                pairs=("optical", "imu"))
