"""``imubench paper``'s report: the paper's Tables III-VI of trials A-D in the virtual lab, the WB-3 EKF and the
InertiaCube3 model, every way of scoring side by side, as :mod:`imubench.experiments.paper` ran and summarised them.
This module renders (tables, CSV, results.json, figures, report.md); what it renders is run there.

As a lab would: each seed is a rig (its trials share the mountings, the field and the Vicon); the
rig is calibrated on its free-rotation trial B (:func:`imubench.pipeline.evaluation.calibrate`), and every
trial goes through the evaluation path (:func:`imubench.pipeline.evaluation.evaluate`) with the rig's
rotations (``rig``: the absolute score, nothing fitted to the output), with the fitted fast method
and, with ``methods`` both, the paper's GA+DTW and the paper's own way of scoring, along the DTW
warp. The report keeps what is its own: RMS roll, pitch, yaw and total errors pooled over the seeds,
the rig's with 95 % moving-block bootstrap intervals of the device's error (1 s blocks; errors are
correlated in time) and the fitted ones as lower bounds (:func:`reads_as`), beside the errors with the true clock and alignment and the paper's values; roll, pitch and yaw only where
they are defined (a fitted alignment of a single-axis trial leaves their split open); figures and
report.md. Outputs in ``out``: ``tables.md``, ``tables.csv``, ``results.json`` (docs/results.md),
figures (PNG and PDF) and ``report.md``.
"""

from __future__ import annotations

import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from imubench import __version__
from imubench.core import rotations as rot
from imubench.core.series import AttitudeSeries
from imubench.pipeline import DeviceScore, Rig, ScoreResult
from imubench.sim import load_trial

TRIALS = ("A", "B", "C", "D")
TABLES = {"A": "III", "B": "IV", "C": "V", "D": "VI"}
DEVICES = ("WB-3", "InertiaCube3")
NAMES = {"WB-3": "wb3", "InertiaCube3": "ic3"}  # device label -> its name in the recording (and the truth)
ESTIMATOR = "wb3"  # the WB-3's raw data go through the paper's R-adaptive EKF
FITTED_METHODS = ("fast", "ga-dtw")  # the fitted alignment methods run beside the rig (not imubench.sync.methods.METHODS)
WB3_RATES = (200.0, 100.0)  # paper section 4: the WB-3 at 200 Hz, and at 100 Hz
#: Alignments drawn from each alignment's uncertainty for the intervals (:func:`imubench.experiments.paper.alignment_draws`).
ALIGNMENT_DRAWS = 20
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

    @property
    def reference(self) -> AttitudeSeries:
        return self.results["rig"].reference

    def device(self, label: str, method: str) -> DeviceScore:
        """The score of device ``label`` ("WB-3", "InertiaCube3") with ``method``."""
        return self.results[method].devices[NAMES[label]]


def scorings(methods: tuple[str, ...]) -> tuple[str, ...]:
    """The ways of scoring a run of ``methods`` shows: the rig, each fitted method, the warped one with GA+DTW."""
    return ("rig", *methods, *(("warped",) if "ga-dtw" in methods else ()))


AXES = ("roll", "pitch", "yaw")


def _named(summary: dict[str, Any]) -> dict[str, Any]:
    """A table cell's summary with its per-axis lists as ``{"roll": ..., "pitch": ..., "yaw": ...}`` (results.json)."""
    out = dict(summary)
    for key in ("rms_deg", "ci95_deg", "true_rms_deg", "scored_rms_deg"):
        if out[key] is not None:
            out[key] = dict(zip(AXES, out[key]))
    return out


def reads_as(scoring: str) -> str:
    """How a way of scoring's numbers read: ``"device error"`` (the rig's: the absolute error, with 95 %
    intervals of the device's error) or ``"lower bound"`` (a fitted scoring's: the fit absorbs the device's
    mean error and lag, so its score sits at or below the device's error, up to the reference's noise, and no
    interval of the device's error can be built from it; printed without an interval)."""
    return "device error" if scoring == "rig" else "lower bound"


def write_outputs(runs: list[Run], methods: tuple[str, ...], summary: dict[str, Any], out: Path, settings: dict[str, Any], *,
                  overwrite: bool) -> dict[str, Any]:
    """Tables (Markdown, CSV, JSON), figures and report.md in ``out`` of the runs and their cells' ``summary`` (scoring ->
    trial -> device -> :func:`imubench.experiments.paper.run_summary`), written into a fresh folder that replaces ``out``
    when complete (an existing ``out`` needs ``overwrite`` and a results.json)."""
    from imubench.io.results import new_folder

    with new_folder(out, overwrite=overwrite, marker="results.json") as tmp:
        return _write_outputs(runs, methods, summary, tmp, settings)


def _write_outputs(runs: list[Run], methods: tuple[str, ...], summary: dict[str, Any], out: Path, settings: dict[str, Any]) -> dict[str, Any]:
    from imubench.io.results import write_csv, write_json, write_text
    from imubench.report import figures

    shown = scorings(methods)
    alignments = [
        {"trial": r.trial, "seed": r.seed, "device": d, "method": m,
         "alignment": r.device(d, m).alignment.as_dict(),
         "truth": r.device(d, m).true_alignment.as_dict()}
        for r in runs for d in DEVICES for m in ("rig", *methods)
    ]
    rigs = {str(r.seed): r.rig.as_dict() for r in runs if r.trial == "B"}
    doc = {"schema": "imubench-paper", "schema_version": 5, "settings": settings,
           "tables": {m: {t: {d: _named(summary[m][t][d]) for d in DEVICES} for t in TRIALS} for m in shown},
           "interval_coverage": interval_coverage(summary, shown), "alignments": alignments, "rigs": rigs,
           "paper_tables_deg": {f"{t}/{d}": dict(zip(AXES, v)) for (t, d), v in PAPER.items()}}
    write_json(doc, out / "results.json")

    def cell(values, k):
        return "" if values is None else f"{values[k]:.4f}"

    rows = [
        [m, t, TABLES[t], d, axis, cell(s["rms_deg"], k) if k < 3 else f"{s['total_rmse_deg']:.4f}",
         cell([c[0] for c in s["ci95_deg"]] if s["ci95_deg"] else None, k) if k < 3 else cell(s["total_ci95_deg"], 0),
         cell([c[1] for c in s["ci95_deg"]] if s["ci95_deg"] else None, k) if k < 3 else cell(s["total_ci95_deg"], 1),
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


def _cells(c: dict[str, Any]) -> list[tuple[float, float, list[float] | None]]:
    """A table cell's (score, true error, 95 % interval or None) for the total and, where defined, roll/pitch/yaw."""
    out = [(c["total_rmse_deg"], c["true_total_rmse_deg"], c["total_ci95_deg"])]
    if c["rms_deg"] is not None:
        out += [(c["rms_deg"][k], c["true_rms_deg"][k], c["ci95_deg"][k] if c["ci95_deg"] else None) for k in range(3)]
    return out


def interval_coverage(summary: dict, shown: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """Per way of scoring, how its numbers read (:func:`reads_as`) and how many of them (trial x device x
    roll/pitch/yaw/total, where defined: ``cells``) hold what they say: for a device error, how many 95 %
    intervals hold the simulation's true error (``covered``); for a lower bound, how many scores are at or below
    it (``bounded``)."""
    out = {}
    for m in shown:
        cells = [c for t in TRIALS for d in DEVICES for c in _cells(summary[m][t][d])]
        if reads_as(m) == "device error":
            out[m] = {"reads_as": "device error", "covered": sum(ci[0] <= true <= ci[1] for _, true, ci in cells), "cells": len(cells)}
        else:
            out[m] = {"reads_as": "lower bound", "bounded": sum(score <= true for score, true, _ in cells), "cells": len(cells)}
    return out


def _coverage_line(coverage: dict[str, dict[str, Any]]) -> str:
    absolute = [f"{SCORINGS[m]} {c['covered']} of {c['cells']}" for m, c in coverage.items() if c["reads_as"] == "device error"]
    bounds = [f"{SCORINGS[m]} {c['bounded']} of {c['cells']}" for m, c in coverage.items() if c["reads_as"] == "lower bound"]
    line = ("**What the numbers hold.** The rig's intervals are 95 % intervals of the device's error: a moving-block "
            "bootstrap of the scored samples (1 s blocks, 1,000 draws, the seeds' samples pooled) in which every draw also "
            f"takes one of {ALIGNMENT_DRAWS} alignments drawn from the alignment's own 1-sigma uncertainties (rotations and "
            "clock offset). An alignment off by a random rotation raises an RMS on average, so each number printed is the RMS "
            "under the stated alignment less that bias (twice the RMS less the draws' median), the centre of its basic-bootstrap "
            "interval (the draws reflected about the RMS; results.json keeps the uncorrected `scored_rms_deg`). The simulation's "
            "true error lies inside them in " + "; ".join(absolute) + " cells (about 95 % of them would be right).")
    if bounds:
        line += (" A fitted score has no interval: the fit absorbs the device's mean error and lag, so it reads as a "
                 "lower bound of the device's error (up to the reference's noise), and no interval of the device's error "
                 "can be built from it. The true error is at or above it in " + "; ".join(bounds) + " cells.")
    return line + " bench/interval_coverage.py measures both over 20 seeds."


def _tables_markdown(summary: dict, shown: tuple[str, ...], settings: dict[str, Any]) -> str:
    lines = [f"# Tables III-VI, reproduced in the virtual lab ({settings['seeds']} seed(s) per trial, WB-3 at {settings['wb3_rate_hz']:g} Hz)", "",
             "RMS roll / pitch / yaw and total error in degrees against the Vicon attitude; the rig's with 95 % intervals of "
             "the device's error (a block bootstrap of the samples and of the alignment's uncertainty), a fitted method's as "
             "lower bounds (below). Each row is one way of scoring the same recordings: **rig** takes every rotation from the rig's "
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
                if s["reads_as"] == "device error":
                    axes = [_ci(s["rms_deg"][k], *s["ci95_deg"][k]) for k in range(3)] if s["rms_deg"] is not None else ["undefined"] * 3
                    total, label = _ci(s["total_rmse_deg"], *s["total_ci95_deg"]), SCORINGS[m]
                else:
                    axes = [f"{v:.2f}" for v in s["rms_deg"]] if s["rms_deg"] is not None else ["undefined"] * 3
                    total, label = f"{s['total_rmse_deg']:.2f}", f"{SCORINGS[m]}: a lower bound"
                lines.append(f"| {d} | {label} | " + " | ".join(axes) + f" | {total} |")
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

    shown = scorings(methods)
    lines = ["# imubench paper report", "",
             f"imubench {__version__}, Python {platform.python_version()}, numpy {np.__version__}; fitted methods: {', '.join(methods)}; "
             f"seeds per trial: {settings['seeds']}; WB-3 at {settings['wb3_rate_hz']:g} Hz; "
             f"experiment run time (before writing) {settings['runtime_s']:.1f} s.", "",
             "The paper's experiment (Sessa et al., trials A-D) in imubench's MuJoCo virtual lab: the WB-3's raw data through "
             "the WB-3 EKF (R-adaptive, section 2.2) and the InertiaCube3 model's own output, each on its own clock and in its "
             "own frames. Each seed is a rig: it is calibrated on its trial B (`imubench calibrate`: the WB-3's q_body and the "
             "field by physics, the InertiaCube3's q_body with q_world from the rig's north) and every trial is scored with "
             "the rig's rotations (method `rig`), beside the fitted methods. Settings of the device models: "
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


