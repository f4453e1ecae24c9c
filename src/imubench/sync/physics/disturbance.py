"""Whether the magnetometer measured one fixed field: the field's heading against position or time, and the offset's steps."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.filters import gaussian_smooth, smooth_known, spans
from imubench.core.resample import positions_at
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.physics.clock import GyroClock
from imubench.sync.physics.field import fit_field, mag_pairs
from imubench.sync.physics.settings import PhysicsSettings

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FieldCheck:
    """Whether the magnetometer measured one fixed field (:func:`field_homogeneity`).

    Attributes:
        heading_p95_deg: the 95th percentile of the field's heading deviation in the reference world,
            degrees, of the field smoothed over ``field_smooth_s``: over time, and where the reference has
            positions, the larger of that and a gradient fitted to its positions smoothed alike (a magnet
            fixed in the room). Smoothed alike, a fast hand's motion (a magnetometer that lags or vibrates in
            step with where it is) is less of a gradient: BROAD 16 gives 2.5 deg where the unsmoothed fit gave 3.5.
        against: ``"over time and against position"`` or ``"over time"``.
        offset_change_uT: the largest step of the magnetometer's offset (device frame), microtesla:
            the mean residual over windows of ``offset_window_s``, split where its two sides' means
            differ most. A hard iron on the device that changed (a magnet attached mid-trial) steps
            by its size there.
        spans_s: reference-time spans where the field is disturbed (either test).
    """

    heading_p95_deg: float
    against: str
    offset_change_uT: float
    spans_s: tuple[tuple[float, float], ...]

    def reasons(self, settings: PhysicsSettings) -> tuple[str, ...]:
        """Why north from this recording cannot be trusted (empty where the field is homogeneous)."""
        out = []
        if self.heading_p95_deg > settings.max_field_heading_deg:
            out.append(f"field_disturbed: the field's heading in the reference world varies by {self.heading_p95_deg:.1f} deg (95th "
                       f"percentile, {self.against}; at most {settings.max_field_heading_deg:g} in a homogeneous field): a magnet or iron "
                       "near the path")
        if self.offset_change_uT > settings.max_offset_change_uT:
            out.append(f"hard_iron_changed: the magnetometer's offset steps by {self.offset_change_uT:.1f} uT between windows of "
                       f"{settings.offset_window_s:g} s (at most {settings.max_offset_change_uT:g}): a magnet or iron "
                       "on the device that moved or was attached mid-recording")
        return tuple(out)

    def as_dict(self) -> dict[str, Any]:
        return {"field_heading_variation_deg": self.heading_p95_deg, "field_variation_against": self.against,
                "mag_offset_change_uT": self.offset_change_uT, "field_disturbed_spans_s": [list(sp) for sp in self.spans_s]}


def field_homogeneity(m_dev: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, field_world: FloatArray, hard_iron: FloatArray,
                      tau: FloatArray, positions: FloatArray | None, settings: PhysicsSettings) -> FieldCheck:
    """How far the magnetometer samples ``m_dev`` (device frame, uT) are from one fixed field
    ``field_world`` (reference world) seen through ``B`` (``r_body``) and the reference (``r_ref_t``,
    world -> body matrices, at reference times ``tau``) with one offset ``hard_iron`` (device frame):
    the field's heading in the world (smoothed over ``field_smooth_s``) over time and against position
    (``positions``, metres, smoothed alike, a gradient fitted to them), and the offset's change between
    windows (:class:`FieldCheck`)."""
    # the offset first: the residual's mean over windows, in the device frame, and its largest step (the split of the windows,
    # two at least on each side, whose two sides' mean offsets differ most: the fit's one offset sits between them)
    residual = m_dev - hard_iron - np.einsum("ij,njk,k->ni", r_body, r_ref_t, field_world)
    win = np.floor((tau - tau[0]) / settings.offset_window_s).astype(np.int64)
    counts = np.bincount(win)
    sums = np.stack([np.bincount(win, weights=residual[:, k]) for k in range(3)], axis=1)
    full = counts >= max(10, 0.5 * counts.max())
    window_means = sums[full] / counts[full, None]
    change, split = 0.0, 0
    for k in range(2, len(window_means) - 1):
        step = float(np.linalg.norm(window_means[:k].mean(axis=0) - window_means[k:].mean(axis=0)))
        if step > change:
            change, split = step, k
    stepped = change > settings.max_offset_change_uT
    side = np.zeros(len(tau), dtype=np.int64)  # where the offset stepped, each side is one field with its own offset
    if stepped:
        side = (win >= np.flatnonzero(full)[split]).astype(np.int64)
    world = np.einsum("nji,nj->ni", r_ref_t, (m_dev - hard_iron) @ r_body)  # R_ref B^T (m - h)
    if stepped:  # each side's own offset: a hard iron attached mid-recording is no heading change
        for k in (0, 1):
            world[side == k] = np.einsum("nji,nj->ni", r_ref_t[side == k], (m_dev[side == k] - hard_iron - np.median(residual[side == k], axis=0)) @ r_body)
    mean = np.median(world, axis=0)
    heading0 = math.atan2(mean[1], mean[0])

    def off(v: FloatArray) -> FloatArray:
        return np.abs(np.degrees(np.angle(np.exp(1j * (np.arctan2(v[:, 1], v[:, 0]) - heading0)))))

    interval = float(np.median(np.diff(tau))) if len(tau) > 1 else 1.0
    sigma = settings.field_smooth_s / max(interval, 1e-9)
    smooth = gaussian_smooth(world, sigma)
    over_time = off(smooth)
    against = "over time"
    variation = float(np.percentile(over_time, 95))
    if positions is not None:  # the smoothed field against the positions smoothed alike: a fast hand's motion, whose delayed or
        # vibrating magnetometer errs in step with where it is, is no field fixed in the room
        known = np.isfinite(positions).all(axis=1)
        if known.sum() >= 100 and np.ptp(positions[known], axis=0).max() > 0.05:
            placed = smooth_known(positions, known, sigma)
            inner = known & np.isfinite(placed).all(axis=1)
            if inner.sum() >= 100:
                x = np.hstack([np.ones((int(inner.sum()), 1)), placed[inner] - placed[inner].mean(axis=0)])
                coef, *_ = np.linalg.lstsq(x, smooth[inner], rcond=None)
                variation = max(variation, float(np.percentile(off(x @ coef), 95)))  # a magnet passed quickly shows over time
                against = "over time and against position"
    bad = over_time > settings.max_field_heading_deg if variation > settings.max_field_heading_deg else np.zeros(len(tau), dtype=bool)
    if stepped:  # the shorter side is the disturbed one
        windows = np.flatnonzero(full)
        moved = np.zeros(len(counts), dtype=bool)
        moved[windows[split:] if split >= len(windows) - split else windows[:split]] = True
        bad |= moved[win]
    return FieldCheck(variation, against, change, spans(tau, bad, settings.field_smooth_s))


def field_check(reference: AttitudeSeries, imu: ImuSeries, clock: GyroClock, r_body: FloatArray,
                settings: PhysicsSettings = PhysicsSettings()) -> FieldCheck:
    """:func:`field_homogeneity` of ``imu``'s magnetometer against ``reference`` with ``q_body`` held (``r_body``,
    as a matrix) on ``clock``, the field and the offset fitted with it."""
    _, m_dev, r_ref_t, tau = mag_pairs(reference, imu, clock.offset_s, clock.drift_ppm, float(clock.latency_s["mag"]), settings)
    return field_check_of(m_dev, r_ref_t, tau, reference, r_body, settings)


def field_check_of(m_dev: FloatArray, r_ref_t: FloatArray, tau: FloatArray, reference: AttitudeSeries, r_body: FloatArray,
                    settings: PhysicsSettings) -> FieldCheck:
    """:func:`field_homogeneity` of magnetometer pairs (:func:`mag_pairs`) with ``B`` (``r_body``) held: the field
    and the offset fitted with it, the reference's positions at the pairs' times."""
    field_world, hard_iron = fit_field(m_dev, r_ref_t, r_body, settings, own_frame=False)[:2]
    return field_homogeneity(m_dev, r_ref_t, r_body, field_world, hard_iron, tau, positions_at(reference, tau), settings)
