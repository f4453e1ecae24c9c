"""Whether the magnetometer measured one fixed field: the field's heading where the device returns to where it was (or,
where it seldom does, against position or time), and the offset's steps."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from imubench.core.filters import gaussian_smooth, smooth_known, spans
from imubench.core.resample import positions_at
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.sync.clock import window_index
from imubench.sync.physics.clock import GyroClock
from imubench.sync.physics.field import fit_field, mag_pairs
from imubench.sync.physics.settings import PhysicsSettings
from imubench.sync.physics.uncertainty import jackknife

FloatArray = NDArray[np.float64]

#: Over this span (seconds) a sample whose position moves by more than MOVING_M (metres) or whose attitude turns by more than
#: MOVING_DEG (degrees) is moving: at rest a revisit repeats everything, the magnetometer's errors too, so it says nothing.
MOVING_SPAN_S, MOVING_M, MOVING_DEG = 1.0, 0.05, 10.0
#: At most this many anchors (moving samples, evenly strided) are compared with each other's revisits: with 1,000 a field check takes
#: 0.03 s on trial B (the pairs within the radius found at once, not per anchor: one per anchor took 1.8 s, 5 times the main job).
MAX_ANCHORS = 1000


@dataclass(frozen=True)
class Revisits:
    """The field's heading deviation compared between visits of one place (:func:`room_fixed_variation`).

    Attributes:
        rms_deg: the RMS of the part of the heading deviation that repeats where the device returns (a field fixed in the
            room), degrees: the square root of the covariance between a moving sample's deviation and the mean of its
            revisits' (0 where that covariance is negative).
        z: that covariance over its 1-sigma (a delete-one jackknife over the recording's windows): how far above what the
            magnetometer's noise and the trial's motion give, which do not repeat with the place.
        revisited: the share of the moving samples (of their evenly strided anchors) that have a revisit.
    """

    rms_deg: float
    z: float
    revisited: float


def room_fixed_variation(deviation_deg: FloatArray, positions: FloatArray, tau: FloatArray, r_ref_t: FloatArray,
                         settings: PhysicsSettings) -> Revisits | None:
    """How much of the field's heading deviation ``deviation_deg`` (degrees, signed, at reference times ``tau``, seconds)
    repeats where the device, at ``positions`` (metres, reference world, smoothed as the deviation; NaN where unknown),
    returns within ``revisit_radius_m`` of where it was at least ``revisit_apart_s`` before or after (``r_ref_t``: the
    reference's world -> body matrices, to tell motion from rest). None where fewer than 100 samples move or under 50
    have a revisit."""
    from scipy.spatial import cKDTree  # only this test needs it: a score of attitudes does not load it

    known = np.isfinite(positions).all(axis=1)
    n = max(1, int(round(MOVING_SPAN_S / max(float(np.median(np.diff(tau))), 1e-9))))
    if len(tau) <= n + 100:
        return None
    moved = np.linalg.norm(positions[n:] - positions[:-n], axis=1) > MOVING_M
    cos_turn = (np.einsum("nij,nij->n", r_ref_t[n:], r_ref_t[:-n]) - 1.0) / 2.0
    turned = cos_turn < math.cos(math.radians(MOVING_DEG))
    moving = np.zeros(len(tau), dtype=bool)
    moving[:-n] = (moved | turned) & known[n:] & known[:-n]
    idx = np.flatnonzero(moving)
    if len(idx) < 100:
        return None
    x = deviation_deg - deviation_deg[idx].mean()
    anchors = idx[:: max(1, -(-len(idx) // MAX_ANCHORS))]  # the revisits among the anchors too: the heading is smoothed
    # over 0.2 s, so a few anchors per visit hold what every sample would, at a fraction of the cost; the pairs within the
    # radius at least revisit_apart_s apart, each counted for both of its anchors
    pairs = cKDTree(positions[anchors]).query_pairs(settings.revisit_radius_m, output_type="ndarray")
    pairs = pairs[np.abs(tau[anchors[pairs[:, 0]]] - tau[anchors[pairs[:, 1]]]) >= settings.revisit_apart_s]
    ends = np.concatenate([pairs[:, 0], pairs[:, 1]])
    others = np.concatenate([pairs[:, 1], pairs[:, 0]])
    counts = np.bincount(ends, minlength=len(anchors))
    sums = np.bincount(ends, weights=x[anchors[others]], minlength=len(anchors))
    has = counts > 0
    kept = anchors[has]
    partner = sums[has] / counts[has]
    if len(kept) < 50:
        return None
    product = x[kept] * partner
    cov = float(product.mean())
    window = window_index(tau[kept], settings.jackknife_windows)
    left_out = np.array([product[window != k].mean() for k in np.unique(window)])
    sigma = jackknife(left_out - left_out.mean())  # NaN with under 3 windows: no z then
    z = cov / sigma if sigma > 0 else (math.inf if sigma == 0 and cov > 0 else 0.0)
    return Revisits(math.sqrt(max(cov, 0.0)), z, len(kept) / len(anchors))


@dataclass(frozen=True)
class FieldCheck:
    """Whether the magnetometer measured one fixed field (:func:`field_homogeneity`).

    Attributes:
        heading_p95_deg: the 95th percentile of the field's heading deviation in the reference world,
            degrees, of the field smoothed over ``field_smooth_s``: over time, and where the reference has
            positions, the larger of that and a gradient fitted to its positions smoothed alike (a magnet
            fixed in the room). Smoothed alike, a fast hand's motion (a magnetometer that lags or vibrates in
            step with where it is) is less of a gradient: BROAD 16 gives 2.5 deg where the unsmoothed fit gave 3.5.
            Over ``max_field_heading_deg`` it is a disturbance whatever ``revisits`` say.
        against: ``"at revisited positions"`` (``revisits`` decides), ``"over time and against position"`` or ``"over time"``.
        offset_change_uT: the largest step of the magnetometer's offset (device frame), microtesla:
            the mean residual over windows of ``offset_window_s``, split where its two sides' means
            differ most. A hard iron on the device that changed (a magnet attached mid-trial) steps
            by its size there.
        spans_s: reference-time spans where the field is disturbed (either test).
        revisits: the heading deviation compared between visits of one place (:func:`room_fixed_variation`), where the
            device returns often enough to judge by it (``min_revisited``), else None.
    """

    heading_p95_deg: float
    against: str
    offset_change_uT: float
    spans_s: tuple[tuple[float, float], ...]
    revisits: Revisits | None = None

    def repeats(self, settings: PhysicsSettings) -> bool:
        """Whether, where the device returns, a room-fixed part of the field's heading is over ``max_room_field_deg`` and
        ``room_field_sigmas`` above what the magnetometer's noise and the motion give."""
        r = self.revisits
        return r is not None and r.rms_deg > settings.max_room_field_deg and r.z >= settings.room_field_sigmas

    def disturbed(self, settings: PhysicsSettings) -> bool:
        """Whether the field's heading varies beyond what a homogeneous field gives: a room-fixed part where the device
        returns (:meth:`repeats`), or, whatever repeats, a 95th percentile over ``max_field_heading_deg`` (a magnet passed
        where the device seldom returns, or in too few visits to tell from noise: the virtual lab's ``magnet`` seed 19 came out
        at 1.16 deg RMS and 2.7 sigma, 7.7 deg at the 95th percentile)."""
        return self.repeats(settings) or self.heading_p95_deg > settings.max_field_heading_deg

    def reasons(self, settings: PhysicsSettings) -> tuple[str, ...]:
        """Why north from this recording cannot be trusted (empty where the field is homogeneous)."""
        out = []
        r = self.revisits
        if self.repeats(settings) and r is not None:
            out.append(f"field_disturbed: where the device returns to where it was, the field's heading repeats a variation of "
                       f"{r.rms_deg:.2f} deg RMS ({r.z:.1f} sigma above what the magnetometer's noise and the motion give; at most "
                       f"{settings.max_room_field_deg:g} in a homogeneous field): a magnet or iron fixed near the path")
        elif self.disturbed(settings):
            out.append(f"field_disturbed: the field's heading in the reference world varies by {self.heading_p95_deg:.1f} deg (95th "
                       f"percentile, {self.against}; at most {settings.max_field_heading_deg:g} in a homogeneous field): a magnet or iron "
                       "near the path")
        if self.offset_change_uT > settings.max_offset_change_uT:
            out.append(f"hard_iron_changed: the magnetometer's offset steps by {self.offset_change_uT:.1f} uT between windows of "
                       f"{settings.offset_window_s:g} s (at most {settings.max_offset_change_uT:g}): a magnet or iron "
                       "on the device that moved or was attached mid-recording")
        return tuple(out)

    def as_dict(self) -> dict[str, Any]:
        r = self.revisits
        return {"field_heading_variation_deg": self.heading_p95_deg, "field_variation_against": self.against,
                "field_room_fixed_deg": r.rms_deg if r else None, "field_room_fixed_z": r.z if r else None,
                "field_revisited": r.revisited if r else None,
                "mag_offset_change_uT": self.offset_change_uT, "field_disturbed_spans_s": [list(sp) for sp in self.spans_s]}


def field_homogeneity(m_dev: FloatArray, r_ref_t: FloatArray, r_body: FloatArray, field_world: FloatArray, hard_iron: FloatArray,
                      tau: FloatArray, positions: FloatArray | None, settings: PhysicsSettings) -> FieldCheck:
    """How far the magnetometer samples ``m_dev`` (device frame, uT) are from one fixed field
    ``field_world`` (reference world) seen through ``B`` (``r_body``) and the reference (``r_ref_t``,
    world -> body matrices, at reference times ``tau``) with one offset ``hard_iron`` (device frame):
    the field's heading in the world (smoothed over ``field_smooth_s``) where the device returns to where it was
    (``positions``, metres, smoothed alike: :func:`room_fixed_variation`), over time and against position (a gradient
    fitted to them), and the offset's change between windows (:class:`FieldCheck`)."""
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

    def signed_off(v: FloatArray) -> FloatArray:
        return np.degrees(np.angle(np.exp(1j * (np.arctan2(v[:, 1], v[:, 0]) - heading0))))

    def off(v: FloatArray) -> FloatArray:
        return np.abs(signed_off(v))

    interval = float(np.median(np.diff(tau))) if len(tau) > 1 else 1.0
    sigma = settings.field_smooth_s / max(interval, 1e-9)
    smooth = gaussian_smooth(world, sigma)
    over_time = off(smooth)
    against = "over time"
    variation = float(np.percentile(over_time, 95))
    revisits = None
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
                revisits = room_fixed_variation(signed_off(smooth), placed, tau, r_ref_t, settings)
                if revisits is not None and revisits.revisited < settings.min_revisited:
                    revisits = None
                if revisits is not None:
                    against = "at revisited positions"
    check = FieldCheck(variation, against, change, (), revisits)
    # where it is disturbed: the smoothed heading beyond the limit of the test that decided (twice the room-fixed RMS)
    limit = 2.0 * settings.max_room_field_deg if check.repeats(settings) else settings.max_field_heading_deg
    bad = over_time > limit if check.disturbed(settings) else np.zeros(len(tau), dtype=bool)
    if stepped:  # the shorter side is the disturbed one
        windows = np.flatnonzero(full)
        moved = np.zeros(len(counts), dtype=bool)
        moved[windows[split:] if split >= len(windows) - split else windows[:split]] = True
        bad |= moved[win]
    return dataclasses.replace(check, spans_s=spans(tau, bad, settings.field_smooth_s))


def field_check(reference: AttitudeSeries, imu: ImuSeries, clock: GyroClock, r_body: FloatArray,
                settings: PhysicsSettings = PhysicsSettings()) -> FieldCheck:
    """:func:`field_homogeneity` of ``imu``'s magnetometer against ``reference`` with ``q_body`` held (``r_body``,
    as a matrix) on ``clock``, the field and the offset fitted with it."""
    _, m_dev, r_ref_t, tau = mag_pairs(reference, imu, clock.offset_s, clock.drift_ppm, clock.latency_s.mag_s, settings)
    return field_check_of(m_dev, r_ref_t, tau, reference, r_body, settings)


def field_check_of(m_dev: FloatArray, r_ref_t: FloatArray, tau: FloatArray, reference: AttitudeSeries, r_body: FloatArray,
                    settings: PhysicsSettings) -> FieldCheck:
    """:func:`field_homogeneity` of magnetometer pairs (:func:`mag_pairs`) with ``B`` (``r_body``) held: the field
    and the offset fitted with it, the reference's positions at the pairs' times."""
    field_world, hard_iron = fit_field(m_dev, r_ref_t, r_body, settings, own_frame=False)[:2]
    return field_homogeneity(m_dev, r_ref_t, r_body, field_world, hard_iron, tau, positions_at(reference, tau), settings)
