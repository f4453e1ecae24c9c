"""What an alignment's stated uncertainty does to its score, and the gate that follows from it.

An absolute alignment (physics, a rig) states a 1-sigma for each quantity it does not know exactly: the clock's
offset and drift, ``q_world``'s north and tilt, ``q_body``. :func:`score_sigma` carries each through the score: the
scored samples are moved by that quantity's 1-sigma (each sign; ``q_body`` about each of its axes by a third of its
square), and the total RMSE recomputed. The larger move of the two signs is that quantity's share; the shares add in
quadrature. A recording that does not identify the alignment well enough to score the device (the share beyond
``Acceptance.max_score_sigma_deg``) fails (:func:`gate`): the errors are then no score, and the reason names the
quantity, its 1-sigma and the fix (a rig calibrated on a recording that identifies it). Pure numpy; no I/O.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from imubench.core import rotations as rot
from imubench.pipeline.score import DeviceScore, ScoredSamples, ScoreSigma
from imubench.sync.alignment import Alignment

FloatArray = NDArray[np.float64]

#: At most this many scored samples are moved (evenly strided): the total RMSE's change, not its value.
MAX_SAMPLES = 20000
#: The quantities an alignment's ``uncertainty`` states, what they are called in a reason, and their unit.
QUANTITIES = (("offset_s", "the clock offset", "s"), ("drift_ppm", "the clock drift", "ppm"), ("world_deg", "north (q_world's heading)", "deg"),
              ("tilt_deg", "the world's tilt (q_world's vertical)", "deg"), ("body_deg", "q_body", "deg"))
#: The share of a rig that this recording measures otherwise (:func:`disagreement_move_deg`): the score's move with the
#: recording's own values, carried into the score's 1-sigma beside the stated quantities'.
DISAGREEMENT = ("rig_disagrees", "the rig's disagreement with this recording (the score moved by its own values)", "deg")


def _strided(samples: ScoredSamples) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The times, reference and device attitudes of at most :data:`MAX_SAMPLES` of ``samples``, evenly strided."""
    pick = np.arange(0, len(samples.t_s), max(1, int(math.ceil(len(samples.t_s) / MAX_SAMPLES))))
    return samples.t_s[pick], samples.q_ref_wxyz[pick], samples.q_dev_wxyz[pick]


def _rates(t: FloatArray, q: FloatArray) -> FloatArray:
    """Body rates (rad/s) of the aligned samples, central differences where the neighbours are one interval away, else 0."""
    if len(t) < 3:
        return np.zeros((len(t), 3))
    w = rot.angular_rate(t, q)
    dt = np.diff(t)
    typical = float(np.median(dt))
    far = np.zeros(len(t), dtype=bool)
    far[1:] |= dt > 1.5 * typical
    far[:-1] |= dt > 1.5 * typical
    w[far] = 0.0
    return w


def _up_of(alignment: Alignment) -> FloatArray:
    vertical = alignment.diagnostics.get("vertical")
    up = np.asarray(vertical["up_world"], dtype=float) if isinstance(vertical, Mapping) and "up_world" in vertical else np.array([0.0, 0.0, 1.0])
    return up / np.linalg.norm(up)


def score_sigma(samples: ScoredSamples, alignment: Alignment) -> ScoreSigma | None:
    """The total RMSE's 1-sigma from ``alignment``'s stated uncertainty, over the scored ``samples`` (``q_ref`` is
    ``q_refworld_refbody``, ``q_dev`` the aligned device, ``q_refworld_refbody`` too, at reference times); None with fewer
    than 10 samples or no stated uncertainty. North turns ``q_world`` about the alignment's vertical (its measured one, else
    +z), the tilt about the world's x and y, ``q_body`` about the reference body's axes; the clock moves the device along
    its own rate (the drift about the samples' middle)."""
    n = len(samples.t_s)
    u = alignment.uncertainty
    sigmas = {key: float(u[key]) for key, _, _ in QUANTITIES if key in u and np.isfinite(u[key]) and float(u[key]) > 0}
    if n < 10 or not sigmas:
        return None
    t, q_ref, q_dev = _strided(samples)
    base = rot.rms_angle_between(q_ref, q_dev, degrees=True)
    up = _up_of(alignment)
    w = _rates(t, q_dev) if "offset_s" in sigmas or "drift_ppm" in sigmas else None

    def world(axis: FloatArray, angle: float) -> FloatArray:
        return rot.multiply(rot.from_rotvec(axis * angle), q_dev)

    def body(axis: FloatArray, angle: float) -> FloatArray:
        return rot.multiply(q_dev, rot.from_rotvec(axis * angle))

    def shifted(dt: FloatArray) -> FloatArray:
        return rot.multiply(q_dev, rot.from_rotvec(w * dt[:, None]))

    def share(moves: list[FloatArray]) -> float:
        return max(abs(rot.rms_angle_between(q_ref, q, degrees=True) - base) for q in moves)

    parts: dict[str, float] = {}
    for key, sigma in sigmas.items():
        if key == "offset_s":
            parts[key] = share([shifted(np.full(len(t), s * sigma)) for s in (1.0, -1.0)])
        elif key == "drift_ppm":
            parts[key] = share([shifted(s * sigma * 1e-6 * (t - 0.5 * (t[0] + t[-1]))) for s in (1.0, -1.0)])
        elif key == "world_deg":
            parts[key] = share([world(up, s * math.radians(sigma)) for s in (1.0, -1.0)])
        elif key == "tilt_deg":
            parts[key] = math.hypot(*(share([world(axis, s * math.radians(sigma)) for s in (1.0, -1.0)]) for axis in np.eye(3)[:2]))
        elif key == "body_deg":
            step = math.radians(sigma) / math.sqrt(3.0)
            parts[key] = float(np.sqrt(sum(share([body(axis, s * step) for s in (1.0, -1.0)]) ** 2 for axis in np.eye(3))))
    return ScoreSigma.of(parts, sigmas)


def _stated(key: str, sigma: float) -> str:
    name, unit = {k: (n, un) for k, n, un in (*QUANTITIES, DISAGREEMENT)}[key]
    return f"{name}, 1-sigma {sigma * 1e3:.2f} ms" if unit == "s" else f"{name}, 1-sigma {sigma:.2f} {unit}"


#: What a device whose alignment the recording does not identify is told to do (the rig workflow).
FIX = ("fix: calibrate the rig on a rotation-rich, undisturbed recording of the same sensors (imubench calibrate), then score "
       "this one with that rig; or accept a larger tolerance")


def disagreement_move_deg(samples: ScoredSamples, alignment: Alignment) -> float | None:
    """How far the total RMSE moves (degrees) when the rotations a rig check found (``diagnostics["rig_check"]``: the
    recording's own vertical and north against the rig's, ``world_rotvec``; its q_body, ``body_rotvec``) are applied to
    the scored samples; None where the check found no disagreement."""
    check = alignment.diagnostics.get("rig_check")
    if not isinstance(check, Mapping) or not check.get("disagrees") or len(samples.t_s) < 10:
        return None
    _, q_ref, q_dev = _strided(samples)
    moved = rot.multiply(rot.multiply(rot.from_rotvec(check.get("world_rotvec", [0.0, 0.0, 0.0])), q_dev),
                         rot.from_rotvec(check.get("body_rotvec", [0.0, 0.0, 0.0])))
    return abs(rot.rms_angle_between(q_ref, moved, degrees=True) - rot.rms_angle_between(q_ref, q_dev, degrees=True))


def gate(device: DeviceScore, tolerance_deg: float) -> DeviceScore:
    """``device`` with its score's 1-sigma from its alignment (:attr:`DeviceScore.score_sigma`), failed (the reason naming
    the quantity that moves it most, its 1-sigma and the fix) where that 1-sigma exceeds ``tolerance_deg``, or where a
    rig that this recording disagrees with (``rig_disagrees``) would move the score by more than ``tolerance_deg`` if the
    recording is right; that move is a share of the 1-sigma too (``rig_disagrees``), so a score that passes states it.
    A device without samples or a stated uncertainty is returned as it is."""
    al = device.alignment
    if al is None or device.samples is None:
        return device
    sigma = score_sigma(device.samples, al)
    move = disagreement_move_deg(device.samples, al)
    if move is not None:  # a rig this recording measures otherwise: how far its own values move the score is part of the score's 1-sigma
        sigma = (sigma or ScoreSigma.of({}, {})).with_part(DISAGREEMENT[0], move, move)
    if sigma is not None:
        device = dataclasses.replace(device, score_sigma=sigma)
    reasons = []
    if move is not None and move > tolerance_deg:
        reasons.append(f"rig_disagrees: this recording measures the rig otherwise ({'; '.join(al.diagnostics['rig_check']['disagrees'])}), and "
                       f"its own values move the total RMSE by {move:.2f} deg (at most {tolerance_deg:g} deg): calibrate the rig again on a "
                       "recording of this session")
    elif sigma is not None and sigma.total_deg > tolerance_deg:
        worst = sigma.largest()
        reasons.append(f"alignment_uncertain: what this recording leaves uncertain moves the total RMSE by {sigma.total_deg:.2f} deg (1-sigma; "
                       f"at most {tolerance_deg:g} deg), most through {_stated(worst, sigma.sigmas[worst])} ({sigma.parts_deg[worst]:.2f} deg of it)")
    if al.status != "ok" or not reasons:
        return device
    fix = () if any(f.startswith("fix") for f in al.failure) else (FIX,)
    return dataclasses.replace(device, alignment=dataclasses.replace(al, status="failed", failure=(*reasons, *al.failure, *fix)))
