"""Accuracy of the WB-3 EKF (R-adaptive and fixed R) and the baselines: synthetic trials A-D and BROAD.

Run: python bench/estimators_accuracy.py [--seeds 3] [--out bench/results]

Synthetic trials: each seed simulates the trial; every estimator runs on the WB-3's raw data
and is scored against the Vicon (marker) attitude with the true clock and frame alignment
from the simulation (``--align truth``), so the errors are the filter's alone. The paper
argues that the R-adaptive accelerometer covariance wins where centripetal acceleration is
strong; the comparison is against fixed R at its best setting from a grid search, per trial
and common to all trials (as the BROAD benchmark chooses parameters), and the R-adaptive
floor gets the same grid treatment.

BROAD trials (``data/broad``, CC BY 4.0): total, heading and inclination RMSE over
the ``movement`` samples, BROAD's own metric. An estimator in another earth convention than
BROAD's ENU is converted by the fixed rotation between the two conventions.

Writes ``estimators_accuracy.md`` and ``estimators_accuracy.json`` in ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
from provenance import write_result

from imubench import io
from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.estimators import estimate
from imubench.io.broad import ATTRIBUTION
from imubench.pipeline.evaluation import Session, evaluate
from imubench.pipeline.score import score
from imubench.sim import load_trial, simulate
from imubench.sync import Alignment

REPO = Path(__file__).resolve().parents[1]
BROAD = REPO / "data" / "broad"
TRIALS = ("A", "B", "C", "D")
BASELINES = ("vqf9d", "madgwick", "mahony", "imufusion", "ic3-euler")
FIXED_GRID = [float(v) for v in np.logspace(-4, 0, 9)]  # acc_var_g2, g^2
FLOOR_GRID = [float(v) for v in np.logspace(-5, -1, 9)]  # acc_var_floor_g2, g^2


def synthetic_runs(seeds: int) -> list[dict]:
    """One entry per (trial, seed): the simulated session (Vicon reference, raw WB-3 data, IC3 output, truth)."""
    return [{"trial": trial, "seed": seed, "session": Session.from_simulation(simulate(load_trial(trial), seed))}
            for trial in TRIALS for seed in range(seeds)]


def synthetic_score(run: dict, name: str, params: dict, device: str = "wb3") -> dict:
    """The errors of estimator ``name`` on the WB-3 (or the InertiaCube3's own output, ``name="device"``), true alignment."""
    s = run["session"]
    one = Session(s.reference, {device: s.devices[device]}, s.truth)
    result = evaluate(one, method="truth", estimator=None if name == "device" else name, params=params)
    return dataclasses.asdict(result.devices[device].errors)


def mean_by_trial(rows: list[dict], key: str = "total_rmse_deg") -> dict[str, float]:
    return {t: float(np.mean([r[key] for r in rows if r["trial"] == t])) for t in TRIALS}


def evaluate_synthetic(runs: list[dict]) -> dict:
    out: dict = {"filters": {}, "fixed_grid": {}, "floor_grid": {}}
    entries = {"wb3 R-adaptive (default)": ("wb3", {}), "wb3 fixed R (default)": ("wb3-fixed", {})}
    entries.update({b: (b, {}) for b in BASELINES})
    entries["InertiaCube3 model (device)"] = ("device", {})
    for label, (name, params) in entries.items():
        rows = [{"trial": r["trial"], **synthetic_score(r, name, params, "ic3" if name == "device" else "wb3")} for r in runs]
        out["filters"][label] = {
            "total": mean_by_trial(rows), "heading": mean_by_trial(rows, "heading_rmse_deg"),
            "inclination": mean_by_trial(rows, "inclination_rmse_deg"),
            "roll": mean_by_trial(rows, "rms_roll_deg"), "pitch": mean_by_trial(rows, "rms_pitch_deg"), "yaw": mean_by_trial(rows, "rms_yaw_deg"),
        }
    for var in FIXED_GRID:
        rows = [{"trial": r["trial"], **synthetic_score(r, "wb3-fixed", {"acc_var_g2": var})} for r in runs]
        out["fixed_grid"][var] = mean_by_trial(rows)
    for floor in FLOOR_GRID:
        rows = [{"trial": r["trial"], **synthetic_score(r, "wb3", {"acc_var_floor_g2": floor})} for r in runs]
        out["floor_grid"][floor] = mean_by_trial(rows)
    return out


def broad_trials() -> dict[str, tuple[AttitudeSeries, ImuSeries]]:
    trials = {}
    for path in sorted(BROAD.glob("*.hdf5")):
        rec = io.read(path)
        trials[path.stem] = (rec.pick(AttitudeSeries, "optical"), rec.pick(ImuSeries, "imu"))
    return trials


def broad_score(ref: AttitudeSeries, imu: ImuSeries, name: str, params: dict) -> dict:
    att = estimate(imu, name, **params)
    conv = earth.convention_of(att.parent)
    q_enu_conv = rot.multiply(rot.conjugate(earth.q_world_earth("enu", 0.0)), earth.q_world_earth(conv, 0.0))
    if conv == "enu":
        result = score(ref, {name: att}, mask="movement")
    else:  # the fixed rotation between two earth conventions, nothing estimated
        alignment = Alignment(q_enu_conv, np.array([1.0, 0.0, 0.0, 0.0]), 0.0, 0.0, f"{conv}->enu")
        result = score(ref, {name: att}, align="convention", alignments={name: alignment}, mask="movement")
    return dataclasses.asdict(result.devices[name].errors)


def evaluate_broad() -> dict:
    trials = broad_trials()
    out: dict = {"trials": list(trials), "filters": {}, "fixed_grid": {}, "floor_grid": {}}
    entries = {"wb3 R-adaptive (default)": ("wb3", {}), "wb3 fixed R (default)": ("wb3-fixed", {})}
    entries.update({b: (b, {}) for b in BASELINES})
    for label, (name, params) in entries.items():
        out["filters"][label] = {t: broad_score(ref, imu, name, params) for t, (ref, imu) in trials.items()}
    for var in FIXED_GRID:
        out["fixed_grid"][var] = {t: broad_score(ref, imu, "wb3-fixed", {"acc_var_g2": var})["total_rmse_deg"] for t, (ref, imu) in trials.items()}
    for floor in FLOOR_GRID:
        out["floor_grid"][floor] = {t: broad_score(ref, imu, "wb3", {"acc_var_floor_g2": floor})["total_rmse_deg"] for t, (ref, imu) in trials.items()}
    return out


def best(grid: dict, keys) -> tuple[dict, float, float]:
    """Per key the best setting and its error; the best common setting (least mean) and its mean."""
    per = {k: min(((v[k], s) for s, v in grid.items())) for k in keys}
    common = min(grid, key=lambda s: np.mean([grid[s][k] for k in keys]))
    return per, common, float(np.mean([grid[common][k] for k in keys]))


def report(syn: dict, broad: dict, seeds: int, seconds: float) -> str:
    lines = ["# Estimator accuracy", "", f"`python bench/estimators_accuracy.py --seeds {seeds}` ({seconds:.0f} s). "
             "Degrees; synthetic: mean over seeds of each trial's RMSE, true alignment; BROAD: `movement` samples.", ""]
    lines += ["## Synthetic trials A-D: total RMSE (heading / inclination)", "", "| filter | " + " | ".join(TRIALS) + " |",
              "| --- |" + " --- |" * len(TRIALS)]
    for label, f in syn["filters"].items():
        lines.append(f"| {label} | " + " | ".join(f"{f['total'][t]:.2f} ({f['heading'][t]:.2f} / {f['inclination'][t]:.2f})" for t in TRIALS) + " |")
    lines += ["", "The paper's metric (RMS roll / pitch / yaw):", "", "| filter | " + " | ".join(TRIALS) + " |", "| --- |" + " --- |" * len(TRIALS)]
    for label, f in syn["filters"].items():
        lines.append(f"| {label} | " + " | ".join(f"{f['roll'][t]:.2f} / {f['pitch'][t]:.2f} / {f['yaw'][t]:.2f}" for t in TRIALS) + " |")
    per_fixed, common_fixed, _ = best(syn["fixed_grid"], TRIALS)
    per_floor, common_floor, _ = best(syn["floor_grid"], TRIALS)
    adaptive = syn["filters"]["wb3 R-adaptive (default)"]["total"]
    lines += ["", "## Does the R-adaptive covariance win? (total RMSE)", "",
              f"Fixed-R grid: acc_var_g2 in {', '.join(f'{v:.0e}' for v in FIXED_GRID)}; R-adaptive floor grid: acc_var_floor_g2 in "
              f"{', '.join(f'{v:.0e}' for v in FLOOR_GRID)}. Best common fixed R: {common_fixed:.0e} g^2; best common floor: {common_floor:.0e} g^2.", "",
              "| trial | R-adaptive default | R-adaptive, best floor (per trial) | R-adaptive, best common floor | fixed R, best per trial | "
              "fixed R, best common | adaptive default - fixed best | adaptive best common - fixed best common |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for t in TRIALS:
        fb, fs = per_fixed[t]
        ab, as_ = per_floor[t]
        ac = syn["floor_grid"][common_floor][t]
        fc = syn["fixed_grid"][common_fixed][t]
        lines.append(f"| {t} | {adaptive[t]:.3f} | {ab:.3f} ({as_:.0e}) | {ac:.3f} | {fb:.3f} ({fs:.0e}) | {fc:.3f} | "
                     f"{adaptive[t] - fb:+.3f} ({100 * (adaptive[t] - fb) / fb:+.0f} %) | {ac - fc:+.3f} ({100 * (ac - fc) / fc:+.0f} %) |")
    trials = broad["trials"]
    lines += ["", "## BROAD trials: total / heading / inclination RMSE", "", "| filter | " + " | ".join(trials) + " |", "| --- |" + " --- |" * len(trials)]
    for label, f in broad["filters"].items():
        lines.append(f"| {label} | " + " | ".join(f"{f[t]['total_rmse_deg']:.2f} / {f[t]['heading_rmse_deg']:.2f} / {f[t]['inclination_rmse_deg']:.2f}" for t in trials) + " |")
    per_b, common_b, mean_b = best(broad["fixed_grid"], trials)
    per_bf, common_bf, mean_bf = best(broad["floor_grid"], trials)
    lines += ["", f"Fixed R on BROAD: best common acc_var_g2 {common_b:.0e} (mean total {mean_b:.3f}); per trial "
              + ", ".join(f"{t}: {v:.3f} ({s:.0e})" for t, (v, s) in per_b.items())
              + f". R-adaptive: best common floor {common_bf:.0e} (mean total {mean_bf:.3f}); per trial "
              + ", ".join(f"{t}: {v:.3f} ({s:.0e})" for t, (v, s) in per_bf.items()) + ".", "", f"BROAD data: {ATTRIBUTION}", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    t0 = time.perf_counter()
    syn = evaluate_synthetic(synthetic_runs(args.seeds))
    broad = evaluate_broad()
    text = report(syn, broad, args.seeds, time.perf_counter() - t0)
    args.out.mkdir(parents=True, exist_ok=True)
    write_result(args.out / "estimators_accuracy.md", text)
    (args.out / "estimators_accuracy.json").write_text(json.dumps({"synthetic": syn, "broad": broad}, indent=1, default=str))
    print(text)


if __name__ == "__main__":
    main()
