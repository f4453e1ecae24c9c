"""Validity of the scores: scored minus true RMS errors, per trial, device and way of scoring.

Run: python bench/sync_validity.py [--seeds 5] [--methods fast,physics,rig,ga-dtw,warped] [--trials A,B,C,D] [--out bench/results]

Per seed (a rig: its trials share the mountings, the field and the Vicon), with the default sensor
model (misalignment, hard iron and all): the rig is calibrated on the seed's trial B, and every
trial is scored through the evaluation path, the WB-3's raw data through the WB-3 EKF and VQF 9D,
and the InertiaCube3 model's own output, by each way of scoring:

* ``fast``: both rotations and the clock fitted to the attitudes (it absorbs the filter's mean error);
* ``physics``: everything from the raw sensors (raw devices only);
* ``rig``: the rig's rotations, only the clock from the recording (on trial B, in-sample);
* ``ga-dtw``: the paper's GA+DTW, scored on its clock line;
* ``warped``: GA+DTW's alignment scored along its warp path, as the paper does;
* ``fast-gyro``: the fast method with q_body from the raw gyro (raw devices only).

A score minus the true score (the same device with the simulation's true clock and alignment) is
what that way of scoring adds or hides. An ideal device (the true attitude with zero-mean 0.5 deg
noise, in arbitrary frames) shows what a fitted method itself costs.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from provenance import write_result
from sync_accuracy import device_stream  # a sibling script in bench/

from imubench.measures.metrics import attitude_errors
from imubench.pipeline.evaluation import AlignOptions, Session, calibrate, evaluate
from imubench.pipeline.score import per_axis_undefined, score
from imubench.sim import load_trial, simulate
from imubench.sync import Alignment

REPO = Path(__file__).resolve().parents[1]
METRICS = ("total_rmse_deg", "rms_roll_deg", "rms_pitch_deg", "rms_yaw_deg")
DEVICES = ("WB-3 EKF", "VQF 9D", "InertiaCube3 model", "ideal device")
FILTERS = {"WB-3 EKF": "wb3", "VQF 9D": "vqf9d"}
RAW_ONLY = ("physics", "fast-gyro")


def _row(trial, seed, device, method, got, true, runtime):
    return {"trial": trial, "seed": seed, "device": device, "method": method, "runtime_s": runtime, "true_total": true.total_rmse_deg,
            **{m: getattr(got, m) - getattr(true, m) for m in METRICS}}


def run_seed(seed: int, trials: list[str], methods: list[str]) -> list[dict]:
    rows = []
    sims = {t: simulate(load_trial(t), seed) for t in dict.fromkeys(["B", *trials])}
    sessions = {t: Session.from_simulation(sim) for t, sim in sims.items()}
    rig = calibrate(sessions["B"]) if "rig" in methods else None
    for trial in trials:
        session = sessions[trial]
        for method in [m for m in methods if m != "warped"]:
            name = "fast" if method == "fast-gyro" else method
            options = AlignOptions(rig=rig if method == "rig" else None, body_from="gyro" if method == "fast-gyro" else "attitude")
            for label, estimator in FILTERS.items():
                devices = ("wb3",) if method in RAW_ONLY or label != "WB-3 EKF" else ("wb3", "ic3")  # the IC3 once
                one = Session(session.reference, {d: session.devices[d] for d in devices}, session.truth, latency_s=session.latency_s)
                result = evaluate(one, method=name, estimator=estimator, options=options)
                for d, dev in result.devices.items():
                    device = label if d == "wb3" else "InertiaCube3 model"
                    rows.append(_row(trial, seed, device, method, dev.errors, dev.true_errors, dev.alignment.runtime_s))
                    if method == "ga-dtw" and "warped" in methods:
                        q_ref, q_dev = dev.details.warped(session.reference, dev.attitude)
                        warped = attitude_errors(q_ref, q_dev)
                        if not dev.alignment.diagnostics.get("observable", True):  # a single-axis split: the axes are undefined
                            warped = per_axis_undefined(warped)
                        rows.append(_row(trial, seed, device, "warped", warped, dev.true_errors, dev.alignment.runtime_s))
                    r = rows[-1]
                    print(trial, seed, device, r["method"], f"{r['total_rmse_deg']:+.3f} (true {r['true_total']:.3f})", flush=True)
        # the ideal device: the true attitude with zero-mean noise in arbitrary frames (fitted methods only)
        ideal, qw, qb, offset, drift = device_stream(sims[trial], "ic3", 0.5, np.random.default_rng(seed))
        true = score(session.reference, {"d": ideal}, align="truth", alignments={"d": Alignment(qw, qb, offset, drift, "truth")}).devices["d"].errors
        for method in [m for m in methods if m in ("fast", "ga-dtw")]:
            dev = evaluate(Session(session.reference, {"ideal": ideal}), method=method).devices["ideal"]
            rows.append(_row(trial, seed, "ideal device", method, dev.errors, true, dev.alignment.runtime_s))
    return rows


def report(rows: list[dict], args, elapsed: float) -> str:
    trials, methods = args.trials.split(","), args.methods.split(",")
    lines = ["# Validity of the scores: scored minus true RMS error (deg)", "",
             f"`python bench/sync_validity.py --seeds {args.seeds} --methods {args.methods} --trials {args.trials}` ({elapsed:.0f} s). "
             "Mean over seeds of scored minus true: total (roll / pitch / yaw; \"-\" where a fitted single-axis split leaves them "
             "undefined). Negative: the score under-reports the error. The rig is calibrated on each seed's trial B (in-sample there).", "",
             "| device | method | " + " | ".join(trials) + " | mean abs (total) |", "| --- | --- |" + " --- |" * (len(trials) + 1)]

    def axis(values):
        v = np.array(values, dtype=float)
        return "-" if np.isnan(v).any() else f"{v.mean():+.2f}"

    for device in DEVICES:
        for method in methods:
            sel = [r for r in rows if r["device"] == device and r["method"] == method]
            if not sel:
                continue
            cells = []
            for trial in trials:
                t = [r for r in sel if r["trial"] == trial]
                cells.append(f"{np.mean([r['total_rmse_deg'] for r in t]):+.3f} ({axis([r['rms_roll_deg'] for r in t])} / "
                             f"{axis([r['rms_pitch_deg'] for r in t])} / {axis([r['rms_yaw_deg'] for r in t])})")
            lines.append(f"| {device} | {method} | " + " | ".join(cells) + f" | {np.mean([abs(r['total_rmse_deg']) for r in sel]):.3f} |")
    first = methods[0]
    lines += ["", "True total RMSE for reference (mean over seeds): " + "; ".join(
        f"{device} " + ", ".join(f"{t} {np.mean([r['true_total'] for r in rows if r['device'] == device and r['trial'] == t and r['method'] == first]):.2f}"
                                 for t in trials) for device in DEVICES if any(r["device"] == device for r in rows)), ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--methods", default="fast,physics,rig,ga-dtw,warped", help="fast, physics, rig, ga-dtw, warped, fast-gyro")
    parser.add_argument("--trials", default="A,B,C,D")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    t0 = time.perf_counter()
    rows = [r for seed in range(args.seeds) for r in run_seed(seed, args.trials.split(","), args.methods.split(","))]
    text = report(rows, args, time.perf_counter() - t0)
    args.out.mkdir(parents=True, exist_ok=True)
    name = "sync_validity.md" if args.methods == "fast,physics,rig,ga-dtw,warped" else f"sync_validity_{args.methods.replace(',', '_')}.md"
    write_result(args.out / name, text)
    print(text)


if __name__ == "__main__":
    main()
