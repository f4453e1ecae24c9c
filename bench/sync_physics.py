"""The physics alignment and the rig calibration against the virtual lab's truth: clock, rotations, scores,
uncertainty coverage.

Run: python bench/sync_physics.py [--seeds 20] [--trials A,B,C,D] [--filters wb3,vqf9d] [--out bench/results]

Per trial and seed (the default sensor model: misalignment, hard iron, bias and all), the WB-3's raw
data go through each filter and through ``evaluate(method="physics")`` and ``method="fast"``. Reported:
the alignment's error against the truth (clock offset at mid-recording and at device time 0, drift,
q_world, q_body), the scored minus true total RMSE of both methods, how often the stated 1-sigma
uncertainties cover the error (nominal: 68 % for the offset and the heading-only q_world, 61 % for the
3-D q_body angle), the flags, and the run time; and, on every trial, how many seeds the motion is
flagged single-axis on (rotation-axis spread of the smoothed reference rates below 0.05).

A seed is a rig (its trials share the mountings, the field and the Vicon): each seed's rig is
calibrated on its trial B (``calibrate``), and trials A, C and D are scored with ``method="rig"``:
the WB-3 through each filter and the InertiaCube3 model's own output, total and per-axis RMS
against the true ones, beside the fitted fast method's.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from provenance import write_result

from imubench.core import rotations as rot
from imubench.pipeline.evaluation import AlignOptions, Session, calibrate, evaluate
from imubench.sim import load_trial, simulate
from imubench.sync.fast import FastSettings, rotation_axis_spread

REPO = Path(__file__).resolve().parents[1]


AXES = ("rms_roll_deg", "rms_pitch_deg", "rms_yaw_deg")


def rig_rows(sessions: dict[str, Session], seed: int, filters: list[str]) -> list[dict]:
    """The seed's rig calibrated on its trial B; every other trial scored with it (and with fast)."""
    rig = calibrate(sessions["B"])
    out = []
    for trial, session in sessions.items():
        if trial == "B":
            continue
        for name in filters:
            results = {m: evaluate(session, method=m, estimator=name, options=AlignOptions(rig=rig) if m == "rig" else AlignOptions())
                       for m in ("rig", "fast")}
            for device in ("wb3", "ic3"):
                if device == "ic3" and name != filters[0]:
                    continue  # the InertiaCube3's own output does not depend on the filter
                dev, fast = results["rig"].devices[device], results["fast"].devices[device]
                true = dev.true_errors
                out.append({"trial": trial, "seed": seed, "device": name if device == "wb3" else "InertiaCube3 model",
                            "rig_minus_true": dev.errors.total_rmse_deg - true.total_rmse_deg,
                            "fast_minus_true": fast.errors.total_rmse_deg - true.total_rmse_deg,
                            "axis_minus_true": [getattr(dev.errors, a) - getattr(true, a) for a in AXES],
                            "fast_axis_minus_true": [getattr(fast.errors, a) - getattr(true, a) for a in AXES],
                            "score_sigma_deg": dev.score_sigma.total_deg if dev.score_sigma is not None else float("nan"),
                            "status": dev.status})
                r = out[-1]
                print(f"rig {trial}{seed} {r['device']}: rig {r['rig_minus_true']:+.3f} fast {r['fast_minus_true']:+.3f} "
                      f"axes {np.round(r['axis_minus_true'], 2).tolist()}", flush=True)
    return out


def run(trials: list[str], seeds: int, filters: list[str]) -> tuple[list[dict], dict[str, list[float]], list[dict]]:
    rows, spreads, rigs = [], {t: [] for t in trials}, []
    for seed in range(seeds):
        sessions = {trial: Session.from_simulation(simulate(load_trial(trial), seed)) for trial in dict.fromkeys(["B", *trials])}
        if "B" in trials and len(trials) > 1:
            rigs += rig_rows({t: s for t, s in sessions.items() if t in trials}, seed, filters)
        for trial in trials:
            full = sessions[trial]
            session = Session(full.reference, {"wb3": full.devices["wb3"]}, full.truth, latency_s=full.latency_s)
            spreads[trial].append(rotation_axis_spread(session.reference)[0])
            for name in filters:
                phys = evaluate(session, method="physics", estimator=name).devices["wb3"]
                fast = evaluate(session, method="fast", estimator=name).devices["wb3"]
                al, tr, u = phys.alignment, phys.true_alignment, phys.alignment.uncertainty
                t_mid = float(np.mean(session.devices["wb3"].t_s))
                mid = (al.offset_s + al.drift_ppm * 1e-6 * t_mid) - (tr.offset_s + tr.drift_ppm * 1e-6 * t_mid)
                true = phys.true_errors.total_rmse_deg
                rows.append({
                    "trial": trial, "seed": seed, "filter": name,
                    "offset_mid_ms": mid * 1e3, "offset0_ms": (al.offset_s - tr.offset_s) * 1e3, "offset_sigma_ms": u["offset_s"] * 1e3,
                    "drift_ppm": al.drift_ppm - tr.drift_ppm, "drift_held": not al.diagnostics["drift_identifiable"],
                    "world_deg": float(np.degrees(rot.angle_between(al.q_world, tr.q_world))), "world_sigma": u["world_deg"],
                    "body_deg": float(np.degrees(rot.angle_between(al.q_body, tr.q_body))), "body_sigma": u["body_deg"],
                    "physics_minus_true": phys.errors.total_rmse_deg - true, "fast_minus_true": fast.errors.total_rmse_deg - true,
                    "true_total": true, "flags": [f.split(":")[0] for f in al.flags], "runtime_s": al.runtime_s,
                })
                r = rows[-1]
                print(f"{trial}{seed} {name}: offset {r['offset0_ms']:+.2f} ms, world {r['world_deg']:.2f}, body {r['body_deg']:.2f}, "
                      f"physics {r['physics_minus_true']:+.3f}, fast {r['fast_minus_true']:+.3f} (true {true:.2f}) {r['flags']}", flush=True)
    return rows, spreads, rigs


def report(rows: list[dict], spreads: dict[str, list[float]], rigs: list[dict], args, elapsed: float) -> str:
    cut = FastSettings().single_axis_spread
    lines = ["# Physics alignment against the truth (virtual lab, default sensor model)", "",
             f"`python bench/sync_physics.py --seeds {args.seeds} --trials {args.trials} --filters {args.filters}` ({elapsed:.0f} s on 2 cores). "
             "Per trial, over the seeds: mean |scored - true| total RMSE (the issue's goal: 0.1 deg, floor 0.15, for the WB-3 EKF on "
             "trial B) and the mean signed gap, beside the fitted fast method's; the alignment's error against the truth (p95 and max); "
             "the share of seeds whose error lies within the stated 1-sigma (nominal 68 % offset and world, 61 % body).", "",
             "| trial | filter | physics mean abs / mean (deg) | fast mean abs / mean (deg) | offset ms p95 / max (at mid) | offset ms max (t_dev 0) | "
             "drift ppm p95 | world deg p95 / max | body deg p95 / max | covered: offset / world / body | flags (seeds) | runtime s max |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for trial in args.trials.split(","):
        for name in args.filters.split(","):
            sel = [r for r in rows if r["trial"] == trial and r["filter"] == name]
            col = {k: np.array([r[k] for r in sel], dtype=float) for k in sel[0] if k not in ("trial", "filter", "flags", "drift_held")}
            cover = lambda e, s: f"{np.mean(np.abs(e) <= s) * 100:.0f} %"
            flags = sorted({f for r in sel for f in r["flags"]})
            flag_text = ", ".join(f"{f} ({sum(f in r['flags'] for r in sel)})" for f in flags) or "-"
            lines.append(
                f"| {trial} | {name} | {np.mean(np.abs(col['physics_minus_true'])):.3f} / {np.mean(col['physics_minus_true']):+.3f} | "
                f"{np.mean(np.abs(col['fast_minus_true'])):.3f} / {np.mean(col['fast_minus_true']):+.3f} | "
                f"{np.percentile(np.abs(col['offset_mid_ms']), 95):.2f} / {np.abs(col['offset_mid_ms']).max():.2f} | {np.abs(col['offset0_ms']).max():.2f} | "
                f"{np.percentile(np.abs(col['drift_ppm']), 95):.1f} | "
                f"{np.percentile(col['world_deg'], 95):.2f} / {col['world_deg'].max():.2f} | {np.percentile(col['body_deg'], 95):.2f} / {col['body_deg'].max():.2f} | "
                f"{cover(col['offset0_ms'], col['offset_sigma_ms'])} / {cover(col['world_deg'], col['world_sigma'])} / {cover(col['body_deg'], col['body_sigma'])} | "
                f"{flag_text} | {col['runtime_s'].max():.2f} |")
    if rigs:
        lines += ["", "## Rig calibration: calibrated on each seed's trial B, held for its trials A, C, D", "",
                  "Mean |scored - true| total RMSE over the seeds (goals: 0.1 deg for the WB-3 EKF, 0.2 for the InertiaCube3) and the "
                  "mean signed gap, beside the fitted fast method's; per-axis: the share of (seed, axis) whose RMS lies within 0.3 deg of "
                  "the true one (goal: all), and the worst; the rig's score 1-sigma (`score_sigma`, from the alignment's stated "
                  "uncertainty: median over the seeds) and how often |scored - true| lies within 2 of it (what the score states, "
                  "covering what is left); the seeds that passed.", "",
                  "| trial | device | rig mean abs / mean (deg) | fast mean abs / mean (deg) | per-axis within 0.3 deg: rig / fast | worst per-axis gap: rig / fast "
                  "| score 1-sigma, deg | within 2 of it | status ok |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for trial in [t for t in args.trials.split(",") if t != "B"]:
            for device in dict.fromkeys(r["device"] for r in rigs):
                sel = [r for r in rigs if r["trial"] == trial and r["device"] == device]
                if not sel:
                    continue
                rig, fast = np.array([r["rig_minus_true"] for r in sel]), np.array([r["fast_minus_true"] for r in sel])
                ax, fax = np.abs([r["axis_minus_true"] for r in sel]), np.abs([r["fast_axis_minus_true"] for r in sel])
                fast_within = "undefined" if np.isnan(fax).any() else f"{np.mean(fax <= 0.3) * 100:.0f} %"  # a fitted single-axis split
                fast_worst = "undefined" if np.isnan(fax).any() else f"{fax.max():.2f}"
                sigma = np.array([r.get("score_sigma_deg", np.nan) for r in sel])
                within = int(np.sum(np.abs(rig) <= 2 * sigma))
                ok = sum(r.get("status") == "ok" for r in sel)
                lines.append(f"| {trial} | {device} | {np.mean(np.abs(rig)):.3f} / {rig.mean():+.3f} | {np.mean(np.abs(fast)):.3f} / {fast.mean():+.3f} | "
                             f"{np.mean(ax <= 0.3) * 100:.0f} % / {fast_within} | {ax.max():.2f} / {fast_worst} | "
                             f"{np.nanmedian(sigma):.3f} | {within} of {len(sel)} | {ok} of {len(sel)} |")
    lines += ["", "## Single-axis detection (rotation-axis spread of the smoothed reference rates; cut-off "
              f"{cut})", "", "| trial | flagged single-axis | spread min / max |", "| --- | --- | --- |"]
    for trial, values in spreads.items():
        v = np.array(values)
        lines.append(f"| {trial} | {int((v < cut).sum())} of {len(v)} | {v.min():.4f} / {v.max():.4f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--trials", default="A,B,C,D")
    parser.add_argument("--filters", default="wb3,vqf9d")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    t0 = time.perf_counter()
    rows, spreads, rigs = run(args.trials.split(","), args.seeds, args.filters.split(","))
    text = report(rows, spreads, rigs, args, time.perf_counter() - t0)
    args.out.mkdir(parents=True, exist_ok=True)
    write_result(args.out / "sync_physics.md", text)
    print(text)


if __name__ == "__main__":
    main()
