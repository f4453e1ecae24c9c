"""From optical markers to the attitude of a rigid body (pure numpy/scipy).

Two methods, both giving ``q_world_body`` (rotates body coordinates into the motion
capture world frame) with the body frame defined by the paper's L-frame construction:

* :func:`three_marker_attitude`, the paper's eq. 1-3: x axis from the origin marker V0 to
  the x-arm marker V3, z = x cross (V2 - V0) normalised, y = z cross x. The paper's eq. 3
  divides by ``4 q0`` (singular near 180 deg) and its ``Z1`` is not normalised; here the
  matrix is orthonormalised and converted with scipy's robust method.
* :func:`fit_attitude`, a least-squares rigid-body fit (Kabsch/Horn, SVD) of a known
  marker layout to every visible marker of each frame. :func:`estimate_layout` measures
  the layout from the recording itself, in the same body frame as the three-marker
  method, so the two are interchangeable.

A frame with too few visible markers is never given a made-up attitude: it becomes a gap
(its timestamp is listed in ``AttitudeSeries.gap_t_s``).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError
from imubench.core.filters import runs
from imubench.core.rotations import from_matrix
from imubench.core.series import AttitudeSeries, MarkerSeries
from imubench.core.threads import in_threads
from imubench.core.wahba import kabsch

FloatArray = NDArray[np.float64]

#: Below this length (m), two markers are taken to coincide and give no direction.
MIN_BASELINE_M = 1e-3

#: The ways :func:`to_attitude` turns markers into an attitude.
METHODS = ("fit", "three")

#: The paper's L-frame markers: origin, x arm, y arm.
DEFAULT_MARKERS = ("V0", "V3", "V2")


#: A frame whose visible markers miss the rigid layout by more than this (RMS, metres) is a misfit:
#: a marker swapped or a ghost (marker noise is 0.1-1 mm).
MAX_FIT_RESIDUAL_M = 0.010
#: The reference mask of misfit frames (:func:`fit_attitude`).
MISFIT_MASK = "marker_misfit"
#: The reference mask of frames whose every visible marker moves as one polynomial: the span was filled
#: across a gap (a spline), not measured (:func:`filled_frames`; the data-health check ``gap_filled``).
FILLED_MASK = "marker_filled"
#: A run of frames whose markers' fourth differences are all under this share of their median is filled.
FILL_SMOOTHNESS = 1e-3
#: ... when it lasts at least this many frames.
FILL_MIN_FRAMES = 8


def _unit(v: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = (norm[..., 0] > MIN_BASELINE_M) & np.isfinite(norm[..., 0])
    return v / np.where(ok[..., None], norm, 1.0), ok


def lframe_matrix(origin: ArrayLike, x_arm: ArrayLike, y_arm: ArrayLike) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Rotation matrices ``R_world_body`` of the paper's eq. 1-2 and where they are defined.

    Columns are the body axes in world coordinates: ``x = (x_arm - origin)/|.|``,
    ``z = x cross (y_arm - origin)`` normalised, ``y = z cross x``. Shapes (T, 3) in,
    (T, 3, 3) and (T,) out; the mask is false where a marker is missing or the three are
    (nearly) collinear.
    """
    o = np.asarray(origin, dtype=float)
    x, ok_x = _unit(np.asarray(x_arm, dtype=float) - o)
    y_aux, ok_y = _unit(np.asarray(y_arm, dtype=float) - o)
    z_raw = np.cross(x, y_aux)
    z_norm = np.linalg.norm(z_raw, axis=-1, keepdims=True)
    ok = ok_x & ok_y & (z_norm[..., 0] > 1e-3)  # arms at least ~0.06 deg from parallel
    z = z_raw / np.where(ok[..., None], z_norm, 1.0)
    y = np.cross(z, x)
    r = np.stack([x, y, z], axis=-1)
    r[~ok] = np.eye(3)
    return r, ok


def _series_from_frames(
    markers: MarkerSeries, r_world_body: FloatArray, ok: NDArray[np.bool_], child: str,
    misfit: NDArray[np.bool_] | None = None,
) -> AttitudeSeries:
    if not ok.any():
        raise ImubenchError("no frame has enough visible markers to give an attitude", source=markers.source)
    return AttitudeSeries(
        markers.t_s[ok],
        from_matrix(r_world_body[ok]),
        parent=markers.frame,
        child=child,
        source=markers.source,
        clock=markers.clock,
        gap_t_s=markers.t_s[~ok],
        masks={name: mask[ok] for name, mask in ((MISFIT_MASK, misfit), (FILLED_MASK, filled_frames(markers.positions_m)))
               if mask is not None and mask[ok].any()},
        positions_m=_centroids(markers.positions_m[ok]),
    )


def filled_frames(positions_m: FloatArray) -> NDArray[np.bool_]:
    """Frames of ``positions_m`` ((T, M, 3), metres, NaN where unseen) inside a span where every seen marker
    moves as one cubic: the fourth difference of each coordinate, which measurement noise keeps near its
    median everywhere else, under :data:`FILL_SMOOTHNESS` of it for :data:`FILL_MIN_FRAMES` frames or more.
    That is a spline's signature: a mocap system filled the span across a gap (Nexus's spline fill)."""
    n = len(positions_m)
    out = np.zeros(n, dtype=bool)
    if n < FILL_MIN_FRAMES + 4:
        return out
    d4 = np.abs(np.diff(positions_m, n=4, axis=0))  # (T-4, M, 3); NaN where a marker is unseen
    seen = np.isfinite(d4).all(axis=2)
    if not seen.any():
        return out
    with warnings.catch_warnings():  # a marker never seen has no median (NaN, not judged): not a warning to the user
        warnings.simplefilter("ignore", RuntimeWarning)
        typical = np.nanmedian(d4[:: max(1, len(d4) // 100_000)], axis=0)  # per marker and axis (a long take, strided)
    if not np.isfinite(typical).any() or np.nanmax(typical) <= 0:
        return out
    quiet = np.where(seen[..., None], d4 <= FILL_SMOOTHNESS * typical, True).all(axis=(1, 2)) & seen.any(axis=1)
    for a, b in runs(quiet, FILL_MIN_FRAMES):
        out[a + 1 : b + 3] = True  # difference k spans frames k..k+4: the quiet run's inner frames
    return out


def _centroids(positions_m: FloatArray) -> FloatArray:
    """The mean of each frame's visible markers (T, 3), metres: where the marker body was."""
    seen = np.isfinite(positions_m).all(axis=2)
    total = np.where(seen[..., None], positions_m, 0.0).sum(axis=1)
    count = seen.sum(axis=1)[:, None]
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def three_marker_attitude(
    markers: MarkerSeries,
    *,
    origin: str = "V0",
    x_arm: str = "V3",
    y_arm: str = "V2",
    child: str = "lframe",
) -> AttitudeSeries:
    """The paper's eq. 1-3: attitude ``q_world_lframe`` from three markers.

    Args:
        markers: trajectories in the motion-capture world frame (``markers.frame``).
        origin, x_arm, y_arm: names of the corner marker (V0), the marker on the x arm
            (V3) and the marker on the y arm (V2).
        child: name given to the body frame.

    Returns:
        ``q_{markers.frame, child}`` on the frames where all three markers are visible;
        the other frames are listed as gaps.
    """
    p = markers.positions_m
    r, ok = lframe_matrix(p[:, markers.index(origin)], p[:, markers.index(x_arm)], p[:, markers.index(y_arm)])
    return _series_from_frames(markers, r, ok, child)


#: Frames fitted together by :func:`estimate_layout` and :func:`fit_attitude`.
FIT_BLOCK = 32768

T = TypeVar("T")


def _each_block(fn: Callable[[int, int], T], n: int) -> list[T]:
    """``fn(lo, hi)`` of each block of :data:`FIT_BLOCK` of ``n`` frames, in order, the blocks shared by a thread per
    core (:func:`imubench.core.threads.in_threads`): numpy lets go of the GIL in their products and SVDs, and each
    frame's fit is its own (the same bits)."""
    return in_threads([functools.partial(fn, lo, min(lo + FIT_BLOCK, n)) for lo in range(0, n, FIT_BLOCK)])


def estimate_layout(
    markers: MarkerSeries, *, origin: str = "V0", x_arm: str = "V3", y_arm: str = "V2"
) -> dict[str, FloatArray]:
    """Marker coordinates in the body frame of :func:`three_marker_attitude`, metres.

    The median, over frames where every marker is visible, of each marker expressed in
    the three-marker frame with its origin at ``origin``.
    """
    p = markers.positions_m
    seen = markers.visible.all(axis=1)

    def block(lo: int, hi: int) -> FloatArray:  # frame by frame, a block of frames at a time
        b = p[lo:hi]
        r, ok = lframe_matrix(b[:, markers.index(origin)], b[:, markers.index(x_arm)], b[:, markers.index(y_arm)])
        ok &= seen[lo:hi]
        rel = b[ok] - b[ok, markers.index(origin)][:, None, :]
        return np.einsum("tji,tmj->tmi", r[ok], rel)  # R^T (p - origin)

    body = np.concatenate(_each_block(block, len(p)))
    if not len(body):
        raise ImubenchError("no frame shows every marker: cannot measure the marker layout", source=markers.source)
    med = np.median(body, axis=0)
    return {name: med[m] for m, name in enumerate(markers.names)}


def fit_attitude(
    markers: MarkerSeries,
    layout: Mapping[str, ArrayLike] | None = None,
    *,
    min_markers: int = 3,
    child: str = "lframe",
    reference_markers: Sequence[str] = ("V0", "V3", "V2"),
) -> AttitudeSeries:
    """Least-squares rigid-body attitude ``q_world_body`` over all visible markers.

    Args:
        markers: trajectories in the motion-capture world frame.
        layout: marker name -> coordinates in the body frame (metres); markers of the
            recording that the layout does not name are ignored. ``None`` measures it
            with :func:`estimate_layout`, using ``reference_markers`` (origin, x arm,
            y arm), so the body frame is the paper's L-frame.
        min_markers: fewest visible layout markers that still give an attitude (>= 3, and
            they must not be collinear).
        child: name given to the body frame.

    Returns:
        ``q_{markers.frame, child}`` on frames with enough markers; the rest are gaps. Frames whose
        markers do not fit the layout (RMS residual over :data:`MAX_FIT_RESIDUAL_M`: swapped or
        ghost markers) are in the mask :data:`MISFIT_MASK` (the data-health check ``glitch``).
    """
    if min_markers < 3:
        raise ImubenchError(f"a rigid-body fit needs at least 3 markers, min_markers={min_markers}")
    if layout is None:
        origin, x_arm, y_arm = reference_markers
        layout = estimate_layout(markers, origin=origin, x_arm=x_arm, y_arm=y_arm)
    names = list(layout)
    cols = [markers.index(n) for n in names]
    body = np.array([np.asarray(layout[n], dtype=float) for n in names])
    if body.shape != (len(names), 3):
        raise ImubenchError(f"expected each layout entry to be 3 coordinates, got shape {body.shape}")
    vis = ~np.isnan(markers.positions_m[:, cols, 0])
    r = np.empty((len(vis), 3, 3))
    rms = np.empty(len(vis))

    def block(lo: int, hi: int) -> None:  # each frame's fit is its own: blocks of frames keep the temporaries small
        pts, seen = markers.positions_m[lo:hi, cols], vis[lo:hi]
        r[lo:hi], t = kabsch(body, pts, seen.astype(float))
        fitted = np.einsum("tij,mj->tmi", r[lo:hi], body) + t[:, None, :]
        sq = np.where(seen, np.sum((pts - fitted) ** 2, axis=-1), 0.0)
        rms[lo:hi] = np.sqrt(sq.sum(axis=1) / np.maximum(seen.sum(axis=1), 1))

    _each_block(block, len(vis))
    ok = vis.sum(axis=1) >= min_markers
    misfit = ok & (rms > MAX_FIT_RESIDUAL_M)
    # collinear visible markers leave the rotation about their line undetermined: whether they are depends on
    # which markers are visible only, so it is decided once per pattern of visible markers
    key = np.zeros(len(vis), dtype=np.uint64)
    for m in range(vis.shape[1]):  # a pattern as bits (beyond 64 markers, the lowest 64 decide which pattern; each is checked)
        key |= vis[:, m].astype(np.uint64) << np.uint64(m % 64)
    first = np.unique(key, return_index=True)[1] if vis.shape[1] <= 64 else np.arange(len(vis))
    patterns = vis[first]
    centred = np.where(patterns[..., None], body[None] - _weighted_mean(body, patterns)[:, None, :], 0.0)
    sv = np.linalg.svd(centred, compute_uv=False)
    baseline_ok = sv[:, 1] > MIN_BASELINE_M
    ok &= baseline_ok[np.searchsorted(key[first], key)] if vis.shape[1] <= 64 else baseline_ok
    return _series_from_frames(markers, r, ok, child, misfit)


def _weighted_mean(body: FloatArray, vis: NDArray[np.bool_]) -> FloatArray:
    n = np.maximum(vis.sum(axis=1), 1)
    return np.einsum("tm,mi->ti", vis.astype(float), body) / n[:, None]


def to_attitude(trajectories: MarkerSeries, *, method: str = "fit", names: Sequence[str] = DEFAULT_MARKERS) -> AttitudeSeries:
    """``q_world_lframe`` from markers: ``"fit"`` (:func:`fit_attitude`, all markers, least squares)
    or ``"three"`` (:func:`three_marker_attitude`, the paper's eq. 1-3), with ``names`` the origin,
    x-arm and y-arm markers."""
    if len(names) != 3:
        raise ImubenchError(f"expected three marker names ORIGIN,X_ARM,Y_ARM, got {list(names)}")
    origin, x_arm, y_arm = names
    if method == "three":
        return three_marker_attitude(trajectories, origin=origin, x_arm=x_arm, y_arm=y_arm)
    if method == "fit":
        return fit_attitude(trajectories, reference_markers=(origin, x_arm, y_arm))
    raise ImubenchError(f"unknown marker method {method!r}: expected one of {list(METHODS)}")
