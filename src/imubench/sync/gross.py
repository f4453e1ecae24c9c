"""Gross input mistakes of an attitude-only pair: quaternions read in the wrong order or conjugated.

Neither mistake is a rotation of either frame (reordering ``w, x, y, z`` as ``x, y, z, w`` and
conjugating are maps of R^4 with determinant -1; ``q -> A q B`` has +1), so no alignment absorbs
it: a fit of the mistaken pair leaves a residual that the corrected pair does not. Where the raw
gyro is there, the rates say it directly (:func:`imubench.sync.physics.rate_mismatch`); for
attitudes alone, :func:`permutation_check` refits the pair with each common mistake undone and
fails the alignment when one of them explains the data far better.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries
from imubench.core.threads import in_threads
from imubench.sync.alignment import Alignment

#: The mistakes tried: name -> what undoes it on a quaternion array (scalar first as read).
MISTAKES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "x, y, z, w order": lambda q: q[:, [3, 0, 1, 2]],
    "conjugated (q_child_parent)": rot.conjugate,
}
#: A fit whose residual is under this (degrees RMS) is not checked: nothing is left for a mistake to explain.
MIN_RESIDUAL_DEG = 1.0
#: A mistake undone that leaves less than this share of the residual is the likely cause.
BETTER_BY = 0.5
#: The pairs are refitted on this much of the recording, seconds, about its middle (an hour costs what two minutes do).
WINDOW_S = 120.0


def middle_window(reference: AttitudeSeries, device: AttitudeSeries, reference_time: Callable[[np.ndarray], np.ndarray],
                  window_s: float = WINDOW_S) -> tuple[AttitudeSeries, AttitudeSeries]:
    """``reference`` and ``device`` cut to ``window_s`` about the reference's middle (the device's part found
    through ``reference_time``, its stamps to the reference clock, with a margin for that clock's error);
    both whole where they are shorter."""
    t_ref = reference.t_s
    if t_ref[-1] - t_ref[0] <= window_s:
        return reference, device
    mid = 0.5 * (t_ref[0] + t_ref[-1])
    keep_ref = np.abs(t_ref - mid) <= window_s / 2
    keep_dev = np.abs(reference_time(device.t_s) - mid) <= window_s / 2 + 10.0
    if keep_ref.sum() < 100 or keep_dev.sum() < 100:
        return reference, device
    return reference.subset(keep_ref), device.subset(keep_dev)


def permutation_check(reference: AttitudeSeries, device: AttitudeSeries, alignment: Alignment,
                      refit: Callable[[AttitudeSeries, AttitudeSeries], float]) -> tuple[str, ...]:
    """Why the pair ``reference`` (``q_refworld_refbody`` as read) and ``device`` (``q_devearth_dev`` as read) looks
    mistaken, given its fast ``alignment``: only a fit that left more than :data:`MIN_RESIDUAL_DEG` is
    checked. On :func:`middle_window` of the pair, each mistake of :data:`MISTAKES` is undone on either
    stream and refitted quickly by ``refit(reference, device)``, the RMS angle a quick fit of the pair leaves
    (the fast method's :func:`~imubench.sync.fast.quick_residual_deg`); one that leaves under
    :data:`BETTER_BY` of the as-given pair's quick residual is named (empty: none is better)."""
    residual_deg = float(alignment.diagnostics.get("residual_rms_deg", np.nan))
    if not np.isfinite(residual_deg) or residual_deg < MIN_RESIDUAL_DEG:
        return ()
    reference, device = middle_window(reference, device, alignment.reference_time)
    try:
        as_given = refit(reference, device)
    except ImubenchError:
        return ()
    tried = [(mistake, undo, which) for mistake, undo in MISTAKES.items() for which in ("reference", "device")]

    def job(undo: Callable[[np.ndarray], np.ndarray], which: str) -> Callable[[], float | None]:
        def run() -> float | None:
            series = reference if which == "reference" else device
            try:
                fixed = dataclasses.replace(series, q_wxyz=undo(np.asarray(series.q_wxyz)))
                return refit(*((fixed, device) if which == "reference" else (reference, fixed)))
            except ImubenchError:
                return None
        return run

    # the four refits at once (a thread each, where the device's fit is not in a thread already): each is its own
    residuals = in_threads([job(undo, which) for _, undo, which in tried])
    best, best_residual = None, as_given
    for (mistake, _, which), r in zip(tried, residuals):
        if r is not None and r < best_residual:
            best, best_residual = (mistake, which), r
    if best is None or best_residual > BETTER_BY * as_given:
        return ()
    mistake, which = best
    return (f"permutation: with the {which}'s quaternions read as {mistake}, the pair fits with {best_residual:.2f} deg RMS left, "
            f"against {as_given:.2f} as given: one of the two files has its quaternions in another order or convention (a w, x, y, z "
            "header over x, y, z, w values; q_parent_child written as q_child_parent; the fit cannot tell which file)",)
