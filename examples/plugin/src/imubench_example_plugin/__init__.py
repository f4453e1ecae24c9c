"""An example imubench plugin: a format, an alignment method, a health check and an estimator.

Each is an object of imubench's own types, named by one entry point in ``pyproject.toml``;
imubench finds them through its registries (``imubench.io.FORMATS``, ``imubench.sync.methods.METHODS``,
``imubench.health.CHECKS``, ``imubench.estimators.ESTIMATORS``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.filters import runs
from imubench.core.resample import slerp_or_nan
from imubench.core.series import AttitudeSeries, ImuSeries, Recording
from imubench.estimators import EstimatorEntry
from imubench.health import Check, Finding, Target, finding_of_runs
from imubench.io.files import new_text_file
from imubench.io.format import Format, by_first_line
from imubench.sync.alignment import Alignment
from imubench.sync.methods import AlignMethod, AlignRequest, Fit

# -- a format: a tab-separated attitude q_parent_child, a header "time w x y z" ----------------------------

HEADER = ("time", "w", "x", "y", "z")


def _sniff(first_line: str) -> bool:
    return tuple(first_line.strip().split("\t")) == HEADER


def read(path: str | os.PathLike[str]) -> Recording:
    """One attitude stream, ``attitude``, parent ``world``, child ``body``."""
    p = Path(path)
    rows = []
    for k, line in enumerate(p.read_text().splitlines()[1:], start=2):
        cells = line.split("\t")
        if len(cells) != 5:
            raise ImubenchError(f"expected 5 tab-separated cells (time, w, x, y, z), got {len(cells)}", source=p, line=k)
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise ImubenchError(f"expected numbers, got {line!r}", source=p, line=k) from None
    if not rows:
        raise ImubenchError("no data rows", source=p)
    data = np.array(rows)
    return Recording({"attitude": AttitudeSeries(data[:, 0], data[:, 1:], "world", "body", source=str(p))}, source=str(p))


def write(series: AttitudeSeries, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    with new_text_file(path, overwrite=overwrite) as fh:
        fh.write("\t".join(HEADER) + "\n")
        for t, q in zip(series.t_s, series.q_wxyz):
            fh.write("\t".join(repr(float(v)) for v in (t, *q)) + "\n")


FORMAT = Format(name="quat-tsv",
                read=read,
                text=True,
                detect=by_first_line(_sniff),
                write=write,
                series_type=AttitudeSeries,
                suffixes=(".qtsv",),
                describes="a tab-separated time, w, x, y, z table (quat-tsv)")


# -- an alignment method: files synchronised and in one body frame; only q_world is fitted ------------------

def _mean_world(request: AlignRequest) -> Fit:
    """``q_world``: the mean of ``q_ref q_dev*`` at the device's samples (the clock and ``q_body`` the identity)."""
    q_ref = slerp_or_nan(request.reference, request.device.t_s, 0.25)
    known = np.isfinite(q_ref).all(axis=1)
    if known.sum() < 10:
        raise ImubenchError(f"device {request.name!r}: fewer than 10 samples inside the reference")
    between = rot.multiply(q_ref[known], rot.conjugate(request.device.q_wxyz[known]))
    q_world = rot.mean_rotation(between)
    spread = float(np.degrees(np.sqrt(np.mean(rot.angle_between(between, q_world) ** 2))))
    return Fit(Alignment(q_world, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, "mean-world", diagnostics={"spread_deg": spread}))


METHOD = AlignMethod("mean-world", "q_world only, the mean rotation (files synchronised, one body frame)", _mean_world)


# -- a health check: the reference at rest for long spans -----------------------------------------------------

REST_RAD_S = 0.05
MIN_REST_S = 5.0
BASELINE_S = 0.2  # the rate over this long: a mocap system's noise between two frames is no motion


def _long_rest(target: Target) -> list[Finding]:
    att = target.series
    k = max(1, int(round(BASELINE_S / float(np.median(np.diff(att.t_s))))))
    rate = np.zeros(len(att))
    rate[k:] = rot.angle_between(att.q_wxyz[k:], att.q_wxyz[:-k]) / (att.t_s[k:] - att.t_s[:-k])
    rests = runs(rate < REST_RAD_S)  # imubench's own helpers: the runs of a flag, and a finding over them
    rests = rests[att.t_s[rests[:, 1] - 1] - att.t_s[rests[:, 0]] >= MIN_REST_S]
    if not len(rests):
        return []
    return [finding_of_runs(target.stream, "long_rest", f"{len(rests)} span(s) of {MIN_REST_S:g} s or more where the reference turns "
                            f"slower than {REST_RAD_S:g} rad/s: nothing to align on there", att.t_s, rests, att.clock, False)]


CHECK = Check(id="long_rest",
              kinds=("reference",),
              run=_long_rest,
              maskable=False,
              thresholds={"rest_rad_s": REST_RAD_S, "min_rest_s": MIN_REST_S},
              summary="reference spans at rest longer than 5 s")


# -- an estimator: the gyro integrated from the identity ------------------------------------------------------

def gyro_only(imu: ImuSeries) -> AttitudeSeries:
    """``q_start_sensor``: the body rates integrated from the identity (each step by the mean rate of its two samples)."""
    w = 0.5 * (imu.gyr_rad_s[1:] + imu.gyr_rad_s[:-1]) * np.diff(imu.t_s)[:, None]
    steps = rot.from_rotvec(w)
    q = np.empty((len(imu), 4))
    q[0] = [1.0, 0.0, 0.0, 0.0]
    for k, dq in enumerate(steps):
        q[k + 1] = rot.multiply(q[k][None], dq[None])[0]
    return AttitudeSeries(imu.t_s, q / np.linalg.norm(q, axis=1, keepdims=True), "gyro_start", imu.frame, source=f"gyro-only: {imu.source}",
                          clock=imu.clock)


#: The estimator's entry: no parameters, its own start frame (heading and tilt arbitrary), no magnetometer needed.
GYRO_ONLY = EstimatorEntry("gyro-only", gyro_only, None, "gyro_start", needs_mag=False, summary="the body rates integrated from the identity")
