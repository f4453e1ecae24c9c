"""``imubench paper``, run: trials A-D simulated per seed (a rig), the rig calibrated on trial B, every trial through the
evaluation path with the rig and each fitted method, and the cells' statistics (RMS pooled over the seeds, the rig's
block-bootstrap intervals with alignments drawn from their stated uncertainty: a Monte Carlo); :mod:`imubench.report.paper`
renders them.

As a lab would: each seed is a rig (its trials share the mountings, the field and the Vicon); the rig is calibrated on its
free-rotation trial B (:func:`imubench.pipeline.calibrate`), and every trial goes through :func:`imubench.pipeline.evaluate`
with the rig's rotations (``rig``: the absolute score, nothing fitted to the output), with the fitted fast method and,
with both ``methods``, the paper's GA+DTW and the paper's own way of scoring, along the DTW warp.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.pipeline import (
    DEFAULT_MAX_INTERVAL_S,
    AlignOptions,
    Session,
    broad_errors_rad,
    calibrate,
    debiased_rms_ci,
    euler_errors_deg,
    evaluate,
    rms,
)
from imubench.report.paper import (
    ALIGNMENT_DRAWS,
    DEVICES,
    ESTIMATOR,
    FITTED_METHODS,
    NAMES,
    TRIALS,
    WB3_RATES,
    Run,
    reads_as,
    scorings,
    write_outputs,
)
from imubench.sim import load_trial, parse_overrides, simulate

__all__ = ["alignment_draws", "interval_hits", "paper", "run_paper", "run_summary", "scored_errors", "summarise"]


def _errors(q_ref: np.ndarray, q_dev: np.ndarray) -> np.ndarray:
    """Per-sample roll / pitch / yaw and total errors (T, 4), degrees."""
    return np.column_stack([euler_errors_deg(q_ref, q_dev), np.degrees(broad_errors_rad(q_ref, q_dev).total)])


def scored_errors(run: Run, label: str, scoring: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """Per-sample errors (T, 4: roll, pitch, yaw, total; degrees) of one way of scoring, the true ones (on
    the clock line, the true alignment), and whether roll, pitch and yaw are defined."""
    dev = run.device(label, "ga-dtw" if scoring == "warped" else scoring)
    true = _errors(dev.true_samples.q_ref_wxyz, dev.true_samples.q_dev_wxyz)
    defined = not np.isnan(dev.errors.rms_roll_deg)
    if scoring == "warped":
        return _errors(*dev.details.warped(run.reference, dev.attitude)), true, defined
    return _errors(dev.samples.q_ref_wxyz, dev.samples.q_dev_wxyz), true, defined


def alignment_draws(run: Run, label: str, scoring: str, n: int = ALIGNMENT_DRAWS, seed: int = 0) -> np.ndarray:
    """The scored samples' errors (n, T, 4) under ``n`` alignments drawn from the alignment's own 1-sigma
    uncertainties: ``q_world`` turned by a normal angle of ``world_deg`` (about the vertical for the rig, whose
    north is what is uncertain; about a random axis otherwise), ``q_body`` by ``body_deg`` about a random axis,
    the clock offset by ``offset_s`` (a NaN uncertainty: not drawn). Samples a drawn clock moves out of the
    device's span keep their scored error. The paper-style (warped) scoring has none: its errors, once."""
    from imubench.core.resample import slerp
    from imubench.pipeline import Alignment

    dev = run.device(label, "ga-dtw" if scoring == "warped" else scoring)
    base = scored_errors(run, label, scoring)[0]
    al = dev.alignment
    if scoring == "warped" or al is None:
        return base[None]
    rng = np.random.default_rng([seed, run.seed, TRIALS.index(run.trial), DEVICES.index(label)])
    u = al.uncertainty

    def sigma(key: str) -> float:
        v = float(u.get(key, float("nan")))
        return v if np.isfinite(v) else 0.0

    s_world, s_body, s_offset = np.radians(sigma("world_deg")), np.radians(sigma("body_deg")), sigma("offset_s")
    t = dev.samples.t_s
    out = np.empty((n, *base.shape))
    for k in range(n):
        if al.method == "rig":
            turn_world = np.array([0.0, 0.0, rng.normal(0.0, s_world)])
        else:
            axis = rng.normal(size=3)
            turn_world = axis / np.linalg.norm(axis) * rng.normal(0.0, s_world)
        axis = rng.normal(size=3)
        turn_body = axis / np.linalg.norm(axis) * rng.normal(0.0, s_body)
        drawn = Alignment(rot.multiply(rot.from_rotvec(turn_world), al.q_world), rot.multiply(al.q_body, rot.from_rotvec(turn_body)),
                          al.offset_s + rng.normal(0.0, s_offset), al.drift_ppm, al.method)
        res = slerp(drawn.apply(dev.attitude, run.reference), t, max_interval_s=DEFAULT_MAX_INTERVAL_S)
        errs = base.copy()
        errs[res.keep] = _errors(dev.samples.q_ref_wxyz[res.keep], res.series.q_wxyz)
        out[k] = errs
    return out


def run_paper(methods: tuple[str, ...], seeds: int, progress: Callable[[str], None] | None = None, *,
              wb3_rate_hz: float = 200.0) -> list[Run]:
    """Per seed: simulate trials A-D (the WB-3 at ``wb3_rate_hz``), calibrate the rig on trial B, and
    evaluate every trial with the rig and with each fitted method."""
    overrides = parse_overrides([f"wb3.rate_hz={wb3_rate_hz:g}"])
    runs = []
    for seed in range(seeds):
        sims = {trial: simulate(load_trial(trial, overrides), seed) for trial in TRIALS}
        sessions = {trial: Session.from_simulation(sim, tuple(NAMES.values())) for trial, sim in sims.items()}
        if progress:
            progress(f"seed {seed}: calibrating the rig on trial B")
        rig = calibrate(sessions["B"])
        options = AlignOptions(rig=rig)
        for trial in TRIALS:
            sim = sims[trial]
            session = sessions[trial]
            run = Run(trial, seed, rig, ic3_intervals_s=np.diff(sim.ic3.t_s), wb3_intervals_s=np.diff(sim.wb3.t_s))
            for method in ("rig", *methods):
                if progress:
                    progress(f"trial {trial}, seed {seed}, {method}")
                run.results[method] = evaluate(session, method=method, estimator=ESTIMATOR, options=options)
            runs.append(run)
    return runs


def _pooled(runs: list[Run], trial: str, device: str, scoring: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """A table cell's scored and true errors (samples x roll/pitch/yaw/total, deg) over the seeds' samples, and
    whether roll/pitch/yaw are defined."""
    parts = [scored_errors(r, device, scoring) for r in runs if r.trial == trial]
    return np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts]), all(p[2] for p in parts)


def _cell(runs: list[Run], trial: str, device: str, scoring: str) -> tuple[np.ndarray, np.ndarray, bool, np.ndarray, int]:
    """:func:`_pooled`'s errors, with the errors under the alignments drawn from their uncertainty and the
    bootstrap's block (one second of samples)."""
    mine = [r for r in runs if r.trial == trial]
    err, true, defined = _pooled(mine, trial, device, scoring)
    rate = 1.0 / float(np.median(np.diff(mine[0].reference.t_s)))
    draws = [alignment_draws(r, device, scoring) for r in mine]
    stack = np.concatenate([np.broadcast_to(d, (max(len(x) for x in draws), *d.shape[1:])) for d in draws], axis=1)
    return err, true, defined, stack, int(round(rate))


def interval_hits(runs: list[Run], trial: str, device: str, scoring: str, levels: tuple[float, ...]) -> dict[float, list[bool]]:
    """Per nominal ``level``, whether each of the cell's intervals (roll, pitch, yaw where defined, and total; the
    same bootstrap as :func:`run_summary`'s, at that level) holds the simulation's true error; a way of scoring
    that :func:`reads_as` a device error only."""
    if reads_as(scoring) != "device error":
        raise ValueError(f"{scoring} scores are lower bounds, without intervals")
    err, true, defined, stack, block = _cell(runs, trial, device, scoring)
    truth = [rms(true[:, k]) for k in range(4)]
    columns = range(4) if defined else (3,)
    out = {}
    for level in levels:
        _, lo, hi = debiased_rms_ci(stack, err, block=block, n_boot=1000, level=level, seed=0)
        out[level] = [bool(lo[k] <= truth[k] <= hi[k]) for k in columns]
    return out


def run_summary(runs: list[Run], trial: str, device: str, scoring: str) -> dict[str, Any]:
    """RMS roll/pitch/yaw and total over the seeds' samples, how they read (:func:`reads_as`), the 95 % interval
    of a device error (a block bootstrap of the samples in which each draw also takes one of the alignments drawn
    from their uncertainty: :func:`alignment_draws`; null for a lower bound), and the true ones; roll/pitch/yaw
    null where undefined. A device error is the RMS under the stated alignment less the bias its uncertainty adds,
    the centre of its basic-bootstrap interval (:func:`~imubench.measures.metrics.debiased_rms_ci`); ``scored_rms_deg`` and
    ``scored_total_rmse_deg`` keep the RMS under the stated alignment itself."""
    if reads_as(scoring) == "device error":
        err, true, defined, stack, block = _cell(runs, trial, device, scoring)
        est, lo, hi = debiased_rms_ci(stack, err, block=block, n_boot=1000, seed=0)
        ci = [[float(lo[k]), float(hi[k])] for k in range(4)]
    else:
        err, true, defined = _pooled(runs, trial, device, scoring)
        ci = None
    scored = [rms(err[:, k]) for k in range(4)]
    values = [float(v) for v in est] if ci is not None else scored
    return {
        "reads_as": reads_as(scoring),
        "rms_deg": values[:3] if defined else None,
        "ci95_deg": ci[:3] if defined and ci else None,
        "total_rmse_deg": values[3],
        "scored_rms_deg": scored[:3] if defined else None,
        "scored_total_rmse_deg": scored[3],
        "total_ci95_deg": ci[3] if ci else None,
        "true_rms_deg": [rms(true[:, k]) for k in range(3)],
        "true_total_rmse_deg": rms(true[:, 3]),
        "n_samples": int(len(err)),
    }


def summarise(runs: list[Run], methods: tuple[str, ...]) -> dict[str, Any]:
    """Every cell's :func:`run_summary`: scoring -> trial -> device."""
    return {m: {t: {d: run_summary(runs, t, d, m) for d in DEVICES} for t in TRIALS} for m in scorings(methods)}


def paper(out: Path, method: str = "fast", seeds: int = 1, *, wb3_rate_hz: float = 200.0, overwrite: bool = False,
          progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the whole job and write its outputs; returns the results document."""
    if method not in (*FITTED_METHODS, "both"):
        raise ImubenchError(f"unknown method {method!r}: expected fast, ga-dtw or both")
    if not (isinstance(seeds, int) and seeds >= 1):
        raise ImubenchError(f"seeds must be a positive integer, got {seeds!r}", option="seeds")
    if wb3_rate_hz not in WB3_RATES:
        raise ImubenchError(f"wb3_rate_hz must be one of the paper's rates {[f'{r:g}' for r in WB3_RATES]} Hz, got {wb3_rate_hz:g}",
                            option="wb3_rate_hz")
    from imubench.io.results import check_new_folder

    out = check_new_folder(out, overwrite=overwrite, marker="results.json")
    methods = FITTED_METHODS if method == "both" else (method,)
    start = time.perf_counter()
    runs = run_paper(methods, seeds, progress, wb3_rate_hz=wb3_rate_hz)
    settings = {"method": method, "seeds": seeds, "wb3_rate_hz": wb3_rate_hz, "runtime_s": time.perf_counter() - start, "trials": list(TRIALS)}
    return write_outputs(runs, methods, summarise(runs, methods), out, settings, overwrite=overwrite)
