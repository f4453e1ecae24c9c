"""``imubench paper``: trials A-D in the virtual lab, the WB-3 EKF and the InertiaCube3 model, scored as
the paper's Tables III-VI, every way of scoring side by side.

As a lab would: each seed is a rig (its trials share the mountings, the field and the Vicon); the
rig is calibrated on its free-rotation trial B (:func:`imubench.evaluate.calibrate`), and every
trial goes through the evaluation path (:func:`imubench.evaluate.evaluate`) with the rig's
rotations (``rig``: the absolute score, nothing fitted to the output), with the fitted fast method
and, with ``--method both``, the paper's GA+DTW and the paper's own way of scoring, along the DTW
warp. The report keeps what is its own: RMS roll, pitch, yaw and total errors pooled over the seeds
with 95 % moving-block bootstrap intervals (1 s blocks; errors are correlated in time), beside the
errors with the true clock and alignment and the paper's values; roll, pitch and yaw only where
they are defined (a fitted alignment of a single-axis trial leaves their split open); figures and
report.md. Outputs in ``out``: ``tables.md``, ``tables.csv``, ``results.json`` (docs/results.md),
figures (PNG and PDF) and ``report.md``.
"""

from __future__ import annotations

import dataclasses
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from imubench import __version__
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries
from imubench.evaluate import AlignOptions, Session, calibrate, evaluate
from imubench.metrics import bootstrap_rms_ci, broad_errors_rad, euler_errors_deg, rms
from imubench.score import DEFAULT_MAX_INTERVAL_S, DeviceScore, ScoreResult
from imubench.sim import load_trial, parse_overrides, simulate
from imubench.sync.rig import Rig

TRIALS = ("A", "B", "C", "D")
TABLES = {"A": "III", "B": "IV", "C": "V", "D": "VI"}
DEVICES = ("WB-3", "InertiaCube3")
NAMES = {"WB-3": "wb3", "InertiaCube3": "ic3"}  # device label -> its name in the recording (and the truth)
ESTIMATOR = "wb3"  # the WB-3's raw data go through the paper's R-adaptive EKF
FITTED_METHODS = ("fast", "ga-dtw")  # the fitted alignment methods run beside the rig (not imubench.sync.methods.METHODS)
WB3_RATES = (200.0, 100.0)  # paper section 4: the WB-3 at 200 Hz, and at 100 Hz
#: the ways of scoring, in table order: label for the tables
SCORINGS = {"rig": "rig (absolute)", "fast": "fast (fitted)", "ga-dtw": "GA+DTW (fitted)", "warped": "paper-style: along the DTW warp"}
PAPER = {  # the paper's Tables III-VI (real hardware), RMS roll / pitch / yaw in degrees
    ("A", "WB-3"): (1.23, 0.9, 2.80), ("A", "InertiaCube3"): (2.25, 1.07, 2.52),
    ("B", "WB-3"): (1.06, 2.54, 3.32), ("B", "InertiaCube3"): (2.07, 5.92, 2.90),
    ("C", "WB-3"): (2.22, 0.63, 1.80), ("C", "InertiaCube3"): (6.57, 2.94, 4.52),
    ("D", "WB-3"): (1.88, 2.69, 1.32), ("D", "InertiaCube3"): (1.06, 1.53, 1.40),
}


@dataclass
class Run:
    """One trial and seed: the evaluation path's result for each method, the rig it used, and the devices'
    sample intervals."""

    trial: str
    seed: int
    rig: Rig
    results: dict[str, ScoreResult] = field(default_factory=dict)  # method -> result (devices "wb3", "ic3")
    ic3_intervals_s: np.ndarray | None = None
    wb3_intervals_s: np.ndarray | None = None
    perfect: Session | None = None  # the same recording with the true L-frame attitude as reference (fitted_estimand)

    @property
    def reference(self) -> AttitudeSeries:
        return self.results["rig"].reference

    def device(self, label: str, method: str) -> DeviceScore:
        """The score of device ``label`` ("WB-3", "InertiaCube3") with ``method``."""
        return self.results[method].devices[NAMES[label]]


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


#: Alignments drawn from each alignment's uncertainty for the intervals (:func:`alignment_draws`).
ALIGNMENT_DRAWS = 20


def alignment_draws(run: Run, label: str, scoring: str, n: int = ALIGNMENT_DRAWS, seed: int = 0) -> np.ndarray:
    """The scored samples' errors (n, T, 4) under ``n`` alignments drawn from the alignment's own 1-sigma
    uncertainties: ``q_world`` turned by a normal angle of ``world_deg`` (about the vertical for the rig, whose
    north is what is uncertain; about a random axis otherwise), ``q_body`` by ``body_deg`` about a random axis,
    the clock offset by ``offset_s`` (a NaN uncertainty: not drawn). Samples a drawn clock moves out of the
    device's span keep their scored error. The paper-style (warped) scoring has none: its errors, once."""
    from imubench.core.resample import slerp
    from imubench.sync import Alignment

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
            run = Run(trial, seed, rig, ic3_intervals_s=np.diff(sim.ic3.t_s), wb3_intervals_s=np.diff(sim.wb3.t_s),
                      perfect=dataclasses.replace(session, reference=sim.true_reference(session.reference)))
            for method in ("rig", *methods):
                if progress:
                    progress(f"trial {trial}, seed {seed}, {method}")
                run.results[method] = evaluate(session, method=method, estimator=ESTIMATOR, options=options)
            runs.append(run)
    return runs


def scorings(methods: tuple[str, ...]) -> tuple[str, ...]:
    """The ways of scoring a run of ``methods`` shows: the rig, each fitted method, the warped one with GA+DTW."""
    return ("rig", *methods, *(("warped",) if "ga-dtw" in methods else ()))


AXES = ("roll", "pitch", "yaw")


def _named(summary: dict[str, Any]) -> dict[str, Any]:
    """A table cell's summary with its per-axis lists as ``{"roll": ..., "pitch": ..., "yaw": ...}`` (results.json)."""
    out = dict(summary)
    for key in ("rms_deg", "ci95_deg", "true_rms_deg"):
        if out[key] is not None:
            out[key] = dict(zip(AXES, out[key]))
    return out


def _cell(runs: list[Run], trial: str, device: str, scoring: str) -> tuple[np.ndarray, np.ndarray, bool, np.ndarray, int]:
    """A table cell's scored and true errors (samples x roll/pitch/yaw/total, deg) over the seeds' samples, whether
    roll/pitch/yaw are defined, the errors under the alignments drawn from their uncertainty, and the
    bootstrap's block (one second of samples)."""
    mine = [r for r in runs if r.trial == trial]
    parts = [scored_errors(r, device, scoring) for r in mine]
    err, true = np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts])
    rate = 1.0 / float(np.median(np.diff(mine[0].reference.t_s)))
    draws = [alignment_draws(r, device, scoring) for r in mine]
    stack = np.concatenate([np.broadcast_to(d, (max(len(x) for x in draws), *d.shape[1:])) for d in draws], axis=1)
    return err, true, all(p[2] for p in parts), stack, int(round(rate))


def interval_of(scoring: str) -> str:
    """What a way of scoring's intervals are intervals of: the rig's of the device's error; a fitted scoring's of
    its own score (a fit absorbs the device's mean error and lag, which no interval about its score can hold)."""
    return "device error" if scoring == "rig" else "fitted score"


def fitted_estimand(runs: list[Run], trial: str, device: str, scoring: str) -> list[float]:
    """What a fitted scoring's interval is an interval of, in the simulation: RMS roll, pitch, yaw and total (deg,
    over the seeds' samples) of the same method scoring the same recording against a perfect reference, the
    L-frame's true attitude at the Vicon's stamps (``Run.perfect``). The rig's estimand is the true error."""
    parts = []
    for r in (r for r in runs if r.trial == trial):
        one = dataclasses.replace(r.perfect, devices={NAMES[device]: r.perfect.devices[NAMES[device]]},
                                  latency_s={k: v for k, v in r.perfect.latency_s.items() if k == NAMES[device]})
        res = evaluate(one, method="ga-dtw" if scoring == "warped" else scoring, estimator=ESTIMATOR)
        dev = res.devices[NAMES[device]]
        parts.append(_errors(*dev.details.warped(res.reference, dev.attitude)) if scoring == "warped"
                     else _errors(dev.samples.q_ref_wxyz, dev.samples.q_dev_wxyz))
    err = np.vstack(parts)
    return [rms(err[:, k]) for k in range(4)]


def interval_hits(runs: list[Run], trial: str, device: str, scoring: str, levels: tuple[float, ...],
                  truth: list[float] | None = None) -> dict[float, list[bool]]:
    """Per nominal ``level``, whether each of the cell's intervals (roll, pitch, yaw where defined, and total; the
    same bootstrap as :func:`run_summary`'s, at that level) holds ``truth`` (RMS roll, pitch, yaw, total; by
    default the simulation's true error)."""
    _, true, defined, stack, block = _cell(runs, trial, device, scoring)
    truth = [rms(true[:, k]) for k in range(4)] if truth is None else truth
    columns = range(4) if defined else (3,)
    out = {}
    for level in levels:
        lo, hi = bootstrap_rms_ci(stack, block=block, n_boot=1000, level=level, seed=0)
        out[level] = [bool(lo[k] <= truth[k] <= hi[k]) for k in columns]
    return out


def run_summary(runs: list[Run], trial: str, device: str, scoring: str) -> dict[str, Any]:
    """RMS roll/pitch/yaw and total over the seeds' samples, their 95 % interval (a block bootstrap of the samples
    in which each draw also takes one of the alignments drawn from their uncertainty: :func:`alignment_draws`),
    and the true ones; roll/pitch/yaw null where undefined."""
    err, true, defined, stack, block = _cell(runs, trial, device, scoring)
    lo, hi = bootstrap_rms_ci(stack, block=block, n_boot=1000, seed=0)
    axes = [rms(err[:, k]) for k in range(3)]
    return {
        "rms_deg": axes if defined else None,
        "ci95_deg": [[float(lo[k]), float(hi[k])] for k in range(3)] if defined else None,
        "total_rmse_deg": rms(err[:, 3]),
        "total_ci95_deg": [float(lo[3]), float(hi[3])],
        "true_rms_deg": [rms(true[:, k]) for k in range(3)],
        "true_total_rmse_deg": rms(true[:, 3]),
        "n_samples": int(len(err)),
    }


def write_outputs(runs: list[Run], methods: tuple[str, ...], out: Path, settings: dict[str, Any], *, overwrite: bool) -> dict[str, Any]:
    """Tables (Markdown, CSV, JSON), figures and report.md in ``out``, written into a fresh folder
    that replaces ``out`` when complete (an existing ``out`` needs ``overwrite`` and a results.json)."""
    from imubench.io.results import new_folder

    with new_folder(out, overwrite=overwrite, marker="results.json") as tmp:
        return _write_outputs(runs, methods, tmp, settings)


def _write_outputs(runs: list[Run], methods: tuple[str, ...], out: Path, settings: dict[str, Any]) -> dict[str, Any]:
    from imubench.io.results import write_csv, write_json, write_text
    from imubench.report import figures

    shown = scorings(methods)
    summary = {m: {t: {d: run_summary(runs, t, d, m) for d in DEVICES} for t in TRIALS} for m in shown}
    alignments = [
        {"trial": r.trial, "seed": r.seed, "device": d, "method": m,
         "alignment": r.device(d, m).alignment.as_dict(),
         "truth": r.device(d, m).true_alignment.as_dict()}
        for r in runs for d in DEVICES for m in ("rig", *methods)
    ]
    rigs = {str(r.seed): r.rig.as_dict() for r in runs if r.trial == "B"}
    doc = {"schema": "imubench-paper", "schema_version": 4, "settings": settings,
           "tables": {m: {t: {d: _named(summary[m][t][d]) for d in DEVICES} for t in TRIALS} for m in shown},
           "interval_coverage": interval_coverage(summary, shown), "alignments": alignments, "rigs": rigs,
           "paper_tables_deg": {f"{t}/{d}": dict(zip(AXES, v)) for (t, d), v in PAPER.items()}}
    write_json(doc, out / "results.json")

    def cell(values, k):
        return "" if values is None else f"{values[k]:.4f}"

    rows = [
        [m, t, TABLES[t], d, axis, cell(s["rms_deg"], k) if k < 3 else f"{s['total_rmse_deg']:.4f}",
         (cell([c[0] for c in s["ci95_deg"]] if s["ci95_deg"] else None, k) if k < 3 else f"{s['total_ci95_deg'][0]:.4f}"),
         (cell([c[1] for c in s["ci95_deg"]] if s["ci95_deg"] else None, k) if k < 3 else f"{s['total_ci95_deg'][1]:.4f}"),
         f"{s['true_rms_deg'][k]:.4f}" if k < 3 else f"{s['true_total_rmse_deg']:.4f}", PAPER[(t, d)][k] if k < 3 else "", s["n_samples"]]
        for m in shown for t in TRIALS for d in DEVICES for s in (summary[m][t][d],) for k, axis in enumerate(("roll", "pitch", "yaw", "total"))
    ]
    header = ["scoring", "trial", "table", "device", "axis", "rms_deg", "ci95_low_deg", "ci95_high_deg", "true_rms_deg", "paper_rms_deg", "n_samples"]
    write_csv(rows, out / "tables.csv", header=header)
    md = _tables_markdown(summary, shown, settings)
    write_text(md, out / "tables.md")
    figs = figures.draw_all(runs, methods, out)
    write_text(_report(md, figs, runs, methods, summary, settings), out / "report.md")
    return doc


def _ci(value: float, lo: float, hi: float) -> str:
    return f"{value:.2f} [{lo:.2f}, {hi:.2f}]"


def interval_coverage(summary: dict, shown: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """Per way of scoring, what its intervals are intervals of (:func:`interval_of`), and how many of them
    (trial x device x roll/pitch/yaw/total, where defined) hold the simulation's true error (``covered``: the
    rig's measured coverage) and have it at or above their lower end (``bounded``: a fitted score is a lower
    bound on the device's error)."""
    out = {}
    for m in shown:
        covered = bounded = cells = 0
        for t in TRIALS:
            for d in DEVICES:
                c = summary[m][t][d]
                pairs = [(c["total_ci95_deg"], c["true_total_rmse_deg"])]
                if c["ci95_deg"] is not None:
                    pairs += [(c["ci95_deg"][k], c["true_rms_deg"][k]) for k in range(3)]
                for (lo, hi), true in pairs:
                    cells += 1
                    covered += int(lo <= true <= hi)
                    bounded += int(lo <= true)
        out[m] = {"interval_of": interval_of(m), "covered": covered, "bounded": bounded, "cells": cells}
    return out


def _coverage_line(coverage: dict[str, dict[str, Any]]) -> str:
    absolute = [f"{SCORINGS[m]} {c['covered']} of {c['cells']}" for m, c in coverage.items() if c["interval_of"] == "device error"]
    fitted = [(SCORINGS[m], c) for m, c in coverage.items() if c["interval_of"] != "device error"]
    line = ("**What the intervals hold.** Each is a moving-block bootstrap of the scored samples (1 s blocks, 1,000 draws, "
            f"the seeds' samples pooled) in which every draw also takes one of {ALIGNMENT_DRAWS} alignments drawn from the "
            "alignment's own 1-sigma uncertainties (rotations and clock offset). The rig's are intervals of the device's "
            "error: the simulation's true error lies inside them in " + "; ".join(absolute) + " cells (about 95 % of them "
            "would be right).")
    if fitted:
        line += (" A fitted scoring's are intervals of its own score (the same method against a perfect reference), not of "
                 "the device's error: a fit absorbs the device's mean error and lag, which no interval about a fitted score "
                 "can hold. The true error lies at or above their lower end in "
                 + "; ".join(f"{name} {c['bounded']} of {c['cells']}" for name, c in fitted)
                 + " cells, and inside them in " + "; ".join(f"{c['covered']} ({name})" for name, c in fitted) + ".")
    return line + " bench/interval_coverage.py measures both over 20 seeds."


def _tables_markdown(summary: dict, shown: tuple[str, ...], settings: dict[str, Any]) -> str:
    lines = [f"# Tables III-VI, reproduced in the virtual lab ({settings['seeds']} seed(s) per trial, WB-3 at {settings['wb3_rate_hz']:g} Hz)", "",
             "RMS roll / pitch / yaw and total error in degrees against the Vicon attitude, with 95 % intervals (a block "
             "bootstrap of the samples and of the alignment's uncertainty: of the device's error for the rig, of the fitted "
             "score itself for a fitted method; below). Each row is one way of scoring the same recordings: **rig** takes every rotation from the rig's "
             "calibration on trial B and only the clock from the recording (the absolute error; on trial B itself the rig is "
             "in-sample); **fitted** methods fit both rotations to the device's output and so absorb its mean error; "
             "**paper-style** scores GA+DTW's alignment along its warp path, as the paper does, so DTW can pair away a lag as well. "
             "\"undefined\": a fitted alignment of a single-axis trial splits one rotation arbitrarily between the frames, "
             "which fixes the total but not roll, pitch and yaw. **true**: the simulation's true clock and alignment; "
             "**paper**: the paper's measurement on real hardware.", "", _coverage_line(interval_coverage(summary, shown)), ""]
    for t in TRIALS:
        lines += [f"## Table {TABLES[t]}: trial {t} ({load_trial(t).description})", "",
                  "| device | scoring | roll | pitch | yaw | total |", "| --- | --- | --- | --- | --- | --- |"]
        for d in DEVICES:
            for m in shown:
                s = summary[m][t][d]
                axes = ([_ci(s["rms_deg"][k], *s["ci95_deg"][k]) for k in range(3)] if s["rms_deg"] is not None else ["undefined"] * 3)
                lines.append(f"| {d} | {SCORINGS[m]} | " + " | ".join(axes) + f" | {_ci(s['total_rmse_deg'], *s['total_ci95_deg'])} |")
            s = summary[shown[0]][t][d]
            lines.append(f"| {d} | true | " + " | ".join(f"{v:.2f}" for v in s["true_rms_deg"]) + f" | {s['true_total_rmse_deg']:.2f} |")
            lines.append(f"| {d} | paper | " + " | ".join(f"{v:.2f}" for v in PAPER[(t, d)]) + " | - |")
        lines.append("")
    return "\n".join(lines)


def _hidden(summary: dict, shown: tuple[str, ...]) -> list[str]:
    """What each way of scoring hides: scored minus true total, per trial and device."""
    lines = ["## What each way of scoring hides", "",
             "Scored minus true total RMSE, degrees (negative: the score under-reports the error).", "",
             "| device | scoring | " + " | ".join(f"trial {t}" for t in TRIALS) + " |", "| --- | --- |" + " --- |" * len(TRIALS)]
    for d in DEVICES:
        for m in shown:
            cells = [f"{summary[m][t][d]['total_rmse_deg'] - summary[m][t][d]['true_total_rmse_deg']:+.2f}" for t in TRIALS]
            lines.append(f"| {d} | {SCORINGS[m]} | " + " | ".join(cells) + " |")
    return lines + [""]


def _versus_paper(summary: dict) -> list[str]:
    """Where imubench's ranking of the two devices differs from the paper's, per trial and axis (rig scores)."""
    lines = ["## Where the virtual lab differs from the paper", "",
             "Per trial and axis, which device the paper's hardware measured as more accurate, and which the virtual lab's "
             "rig scores say (WB-3 EKF / InertiaCube3 model, degrees):", "",
             "| trial | axis | paper WB-3 / IC3 | imubench WB-3 / IC3 | same winner |", "| --- | --- | --- | --- | --- |"]
    differ = []
    for t in TRIALS:
        for k, axis in enumerate(("roll", "pitch", "yaw")):
            pw, pi = PAPER[(t, "WB-3")][k], PAPER[(t, "InertiaCube3")][k]
            sw, si = summary["rig"][t]["WB-3"]["rms_deg"][k], summary["rig"][t]["InertiaCube3"]["rms_deg"][k]
            same = (pw < pi) == (sw < si)
            lines.append(f"| {t} | {axis} | {pw:.2f} / {pi:.2f} | {sw:.2f} / {si:.2f} | {'yes' if same else '**no**'} |")
            if not same:
                differ.append(f"{t} {axis}")
    paper_ic3 = [f"{t} {axis}" for t in TRIALS for k, axis in enumerate(("roll", "pitch", "yaw")) if PAPER[(t, "InertiaCube3")][k] < PAPER[(t, "WB-3")][k]]
    ours_ic3 = [f"{t} {axis}" for t in TRIALS for k, axis in enumerate(("roll", "pitch", "yaw"))
                if summary["rig"][t]["InertiaCube3"]["rms_deg"][k] < summary["rig"][t]["WB-3"]["rms_deg"][k]]
    d_wb3 = summary["rig"]["D"]["WB-3"]["rms_deg"]
    lines += ["", f"The rankings differ in: {', '.join(differ) or 'none'}. The InertiaCube3 is the more accurate in the paper in "
              f"{', '.join(paper_ic3) or 'nothing'}, and in the virtual lab in {', '.join(ours_ic3) or 'nothing'}. "
              f"Trial D (pitch swings) shows the largest gap: there the paper's WB-3 measured {PAPER[('D', 'WB-3')][0]:.2f} / "
              f"{PAPER[('D', 'WB-3')][1]:.2f} deg roll / pitch against its InertiaCube3's {PAPER[('D', 'InertiaCube3')][0]:.2f} / "
              f"{PAPER[('D', 'InertiaCube3')][1]:.2f}, where the virtual lab's WB-3 EKF scores {d_wb3[0]:.2f} / {d_wb3[1]:.2f} deg. "
              "Its WB-3 model has only the error "
              "sources that sim_models/defaults.toml lists (noise, bias and its walk, gain, axis misalignment, hard iron, the "
              "low-passes, 12-bit quantisation, off-centre mounting); what raised the real WB-3's pitch-swing errors is not "
              "among them. Candidates, none modelled: magnetic disturbance near the tripod's pitch hinge, a larger real "
              "accelerometer misalignment or nonlinearity under the swings' tangential acceleration, and the EKF's "
              "R-adaptation reacting to it. The InertiaCube3 model's parameters were chosen for Table II's static accuracy "
              "and the magnitudes of Tables III-VI, not fitted to each trial; with one seed a per-axis ranking can turn on "
              "a few hundredths of a degree (see the intervals in the tables).", ""]
    return lines


def _report(tables_md: str, figs: dict[str, str], runs: list[Run], methods: tuple[str, ...], summary: dict, settings: dict[str, Any]) -> str:
    from imubench.core import rotations as rot

    shown = scorings(methods)
    lines = ["# imubench paper report", "",
             f"imubench {__version__}, Python {platform.python_version()}, numpy {np.__version__}; fitted methods: {', '.join(methods)}; "
             f"seeds per trial: {settings['seeds']}; WB-3 at {settings['wb3_rate_hz']:g} Hz; "
             f"experiment run time (before writing) {settings['runtime_s']:.1f} s.", "",
             "The paper's experiment (Sessa et al., trials A-D) in imubench's MuJoCo virtual lab: the WB-3's raw data through "
             "the WB-3 EKF (R-adaptive, section 2.2) and the InertiaCube3 model's own output, each on its own clock and in its "
             "own frames. Each seed is a rig: it is calibrated on its trial B (`imubench calibrate`: the WB-3's q_body and the "
             "field by physics, the InertiaCube3's q_body with q_world from the rig's north) and every trial is scored with "
             "the rig's rotations (`--rig`), beside the fitted methods. Settings of the device models: "
             "sim_models/defaults.toml; methods: docs/sync.md.", ""]
    lines += _hidden(summary, shown)
    lines += _versus_paper(summary)
    lines += ["## Alignments against the truth", "", "| trial | seed | device | method | world deg | body deg | offset ms | drift ppm | flags |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs:
        for d, m in ((d, m) for d in DEVICES for m in ("rig", *methods)):
            al, tr = r.device(d, m).alignment, r.device(d, m).true_alignment
            flags = ", ".join(f.split(":")[0] for f in al.flags) or "-"
            lines.append(f"| {r.trial} | {r.seed} | {d} | {m} | {np.degrees(rot.angle_between(al.q_world, tr.q_world)):.2f} | "
                         f"{np.degrees(rot.angle_between(al.q_body, tr.q_body)):.2f} | {(al.offset_s - tr.offset_s) * 1e3:+.2f} | "
                         f"{al.drift_ppm - tr.drift_ppm:+.1f} | {flags} |")
    lines += ["", "A fitted alignment of a single-axis trial (A, C, D) leaves one rotation split arbitrarily between q_world and "
              "q_body: its large world/body errors do not change the aligned attitude. The rig's WB-3 clock comes from its raw "
              "gyro with the declared sensor latency taken out, so the EKF's lag is scored; the InertiaCube3, with attitudes "
              "only, is timed by them, and its lag (its data are about 5 ms old at their stamps) goes into its offset.", ""]
    lines += [tables_md.replace("# Tables", "## Tables", 1), "", "## Figures", ""]
    for title, name in figs.items():
        lines += [f"### {title}", "", f"![{title}]({name})", ""]
    return "\n".join(lines)


def paper(out: Path, method: str = "fast", seeds: int = 1, *, wb3_rate_hz: float = 200.0, overwrite: bool = False,
          progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the whole job and write its outputs; returns the results document."""
    if method not in (*FITTED_METHODS, "both"):
        raise ImubenchError(f"unknown method {method!r}: expected fast, ga-dtw or both")
    if not (isinstance(seeds, int) and seeds >= 1):
        raise ImubenchError(f"--seeds must be a positive integer, got {seeds!r}")
    if wb3_rate_hz not in WB3_RATES:
        raise ImubenchError(f"--wb3-rate must be one of the paper's rates {[f'{r:g}' for r in WB3_RATES]} Hz, got {wb3_rate_hz:g}")
    from imubench.io.results import check_new_folder

    out = check_new_folder(out, overwrite=overwrite, marker="results.json")
    methods = FITTED_METHODS if method == "both" else (method,)
    start = time.perf_counter()
    runs = run_paper(methods, seeds, progress, wb3_rate_hz=wb3_rate_hz)
    settings = {"method": method, "seeds": seeds, "wb3_rate_hz": wb3_rate_hz, "runtime_s": time.perf_counter() - start, "trials": list(TRIALS)}
    return write_outputs(runs, methods, out, settings, overwrite=overwrite)
