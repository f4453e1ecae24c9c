"""Validity of the scores: scored RMS errors minus the true ones, per method, trial and device.

Run: python bench/sync_validity.py [--seeds 2] [--methods fast,ga-dtw] [--out bench/results]

For each trial A-D and seed, the WB-3 (raw data through the WB-3 EKF) and the InertiaCube3
model are scored against the Vicon attitude three ways: with the true clock and alignment
(the truth), with the fast method and with GA+DTW. A score minus the true score is what the
alignment adds or hides. An alignment fitted to attitudes absorbs the estimator's mean
error (it under-reports); GA+DTW's warping also hides genuine lag. An ideal device (the
true attitude, zero-mean noise of 0.5 deg) shows what the method itself costs.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from sync_accuracy import device_stream  # a sibling script in bench/

from imubench.evaluate import AlignOptions, Session, evaluate
from imubench.score import score
from imubench.sim import load_trial, simulate
from imubench.sync import Alignment

REPO = Path(__file__).resolve().parents[1]
METRICS = ("total_rmse_deg", "rms_roll_deg", "rms_pitch_deg", "rms_yaw_deg")
LABELS = {"wb3": "wb3 (WB-3 EKF)", "ic3": "ic3 (model)", "ideal device": "ideal device"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--methods", default="fast,ga-dtw", help="fast, fast-gyro (q_body from the WB-3's raw gyro), ga-dtw")
    parser.add_argument("--trials", default="A,B,C,D")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    methods = args.methods.split(",")
    rows = []
    t0 = time.perf_counter()
    for trial in args.trials.split(","):
        for seed in range(args.seeds):
            sim = simulate(load_trial(trial), seed)
            session = Session.from_simulation(sim)
            ideal, qw, qb, offset, drift = device_stream(sim, "ic3", 0.5, np.random.default_rng(seed))
            ideal_session = Session(session.reference, {"ideal device": ideal})
            ideal_truth = Alignment(qw, qb, offset, drift, "truth")
            true = {"ideal device": score(session.reference, {"d": ideal}, align="truth", alignments={"d": ideal_truth}).devices["d"].errors}
            for method in methods:
                gyro = method == "fast-gyro"  # q_body from the WB-3's raw gyro (only the WB-3 has one)
                options = AlignOptions(body_from="gyro" if gyro else "attitude")
                results = evaluate(session if not gyro else Session(session.reference, {"wb3": sim.wb3}, session.truth),
                                   method="fast" if gyro else method, estimator="wb3", options=options).devices
                if not gyro:
                    results = {**results, **evaluate(ideal_session, method=method).devices}
                for key, dev in results.items():
                    name = LABELS[key]
                    truth = true.get(key, dev.true_errors)
                    got, al = dev.errors, dev.alignment
                    rows.append({"trial": trial, "seed": seed, "device": name, "method": method, "runtime_s": al.runtime_s,
                                 **{m: getattr(got, m) - getattr(truth, m) for m in METRICS}, "true_total": truth.total_rmse_deg})
                    print(trial, seed, name, method, f"{rows[-1]['total_rmse_deg']:+.3f}", f"(true {truth.total_rmse_deg:.3f})", f"{al.runtime_s:.1f} s", flush=True)
    lines = ["# Validity of the scores: scored minus true RMS error (deg)", "",
             f"`python bench/sync_validity.py --seeds {args.seeds} --methods {args.methods}` ({time.perf_counter() - t0:.0f} s). "
             "Mean over seeds; total (roll / pitch / yaw). Negative: the method under-reports the error.", "",
             "| device | method | " + " | ".join(args.trials.split(",")) + " | max runtime s |", "| --- | --- |" + " --- |" * (len(args.trials.split(",")) + 1)]
    for name in ("wb3 (WB-3 EKF)", "ic3 (model)", "ideal device"):
        for method in methods:
            sel = [r for r in rows if r["device"] == name and r["method"] == method]
            if not sel:
                continue
            cells = []
            for trial in args.trials.split(","):
                t = [r for r in sel if r["trial"] == trial]
                cells.append(f"{np.mean([r['total_rmse_deg'] for r in t]):+.3f} ({np.mean([r['rms_roll_deg'] for r in t]):+.2f} / "
                             f"{np.mean([r['rms_pitch_deg'] for r in t]):+.2f} / {np.mean([r['rms_yaw_deg'] for r in t]):+.2f})")
            lines.append(f"| {name} | {method} | " + " | ".join(cells) + f" | {max(r['runtime_s'] for r in sel):.1f} |")
    true_rows = [r for r in rows if r["method"] == methods[0]]
    lines += ["", "True total RMSE for reference: " + "; ".join(
        f"{name} " + ", ".join(f"{t} {np.mean([r['true_total'] for r in true_rows if r['device'] == name and r['trial'] == t]):.2f}" for t in args.trials.split(","))
        for name in ("wb3 (WB-3 EKF)", "ic3 (model)", "ideal device")), ""]
    text = "\n".join(lines)
    args.out.mkdir(parents=True, exist_ok=True)
    name = "sync_validity.md" if args.methods == "fast,ga-dtw" else f"sync_validity_{args.methods.replace(',', '_')}.md"
    (args.out / name).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
