"""The fast synchronisation and alignment method against known truth: the issue's goals on trial B.

Run: python bench/sync_accuracy.py [--seeds 20] [--trial B] [--noise-deg 0.5]

Per seed: trial B is simulated with Vicon occlusions (gaps); the device stream is the true
L-frame attitude seen through an arbitrary q_world (uniform on SO(3): the frames need not
share a vertical axis) and q_body (uniform on SO(3)), plus rotation noise of the given RMS
angle, stamped by a clock with offset within +-2 s and drift within +-100 ppm, at two timings:
the InertiaCube3's irregular host reads (Fig. 6) with 1 ms stamp jitter, and a regular
200 Hz stream (the WB-3's) with 0.2 ms jitter (1 ms would reorder 5 ms samples). Goals: rotation errors <= 0.05 deg (95th percentile), offset error <= 0.5 ms,
drift error <= 2 ppm, <= 0.5 s per device and trial.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from provenance import write_result
from scipy.spatial.transform import Rotation

from imubench.core import rotations as rot
from imubench.core.markers import to_attitude
from imubench.pipeline.evaluation import AlignOptions, Session, evaluate
from imubench.sim import load_trial, parse_overrides, simulate
from imubench.sim.devices import Clock, ideal_device, poll_times
from imubench.sync.fast import FastSettings


def device_stream(sim, timing: str, noise_deg: float, rng: np.random.Generator):
    """A clean device: the true attitude in random frames, on a random clock, with rotation noise."""
    q_world = rot.from_rotation(Rotation.random(random_state=rng))
    q_body = rot.from_rotation(Rotation.random(random_state=rng))
    clock = Clock(rng.uniform(-2, 2), rng.uniform(-100, 100), 0.001 if timing == "ic3" else 0.0002)
    duration = sim.trial.duration_s
    if timing == "ic3":
        t_true = poll_times(sim.trial.config["ic3"], duration, clock.rate, rng)
    else:
        t_true = clock.sample_times(200.0, duration)[1]
    dev = ideal_device(sim.truth, t_true, q_world, q_body, clock, np.radians(noise_deg), rng)
    offset, drift = clock.to_reference()
    return dev, q_world, q_body, offset, drift


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--trial", default="B")
    parser.add_argument("--noise-deg", type=float, default=0.5)
    parser.add_argument("--increment-s", type=float, default=FastSettings().increment_s, help="rotation-increment baseline")
    parser.add_argument("--json", help="also write every seed's errors to this JSON file")
    args = parser.parse_args()
    rows = {"ic3": [], "wb3": []}
    for seed in range(args.seeds):
        sim = simulate(load_trial(args.trial, parse_overrides(["vicon.occlusion_rate_hz=0.1", "vicon.occlusion_mean_s=0.3"])), seed)
        ref = to_attitude(sim.vicon, method="three")
        rng = np.random.default_rng(1000 + seed)
        for timing in rows:
            dev, q_world, q_body, offset, drift = device_stream(sim, timing, args.noise_deg, rng)
            options = AlignOptions(settings=FastSettings(increment_s=args.increment_s))
            al = evaluate(Session(ref, {"device": dev}), method="fast", options=options).devices["device"].alignment
            runtime = al.runtime_s  # the method's own time (scoring not included)
            rows[timing].append({
                "world_deg": float(np.degrees(rot.angle_between(al.q_world, q_world))),
                "body_deg": float(np.degrees(rot.angle_between(al.q_body, q_body))),
                "offset_ms": abs(al.offset_s - offset) * 1e3,
                "drift_ppm": abs(al.drift_ppm - drift) if al.diagnostics["drift_identifiable"] else np.nan,
                "drift_sigma_ppm": al.uncertainty["drift_ppm"],
                "runtime_s": runtime,
                "gaps": len(ref.gap_t_s),
            })
    lines = [f"# Fast method on trial {args.trial}: {args.seeds} seeds, device noise {args.noise_deg} deg RMS, Vicon gaps", "",
             f"`python bench/sync_accuracy.py --seeds {args.seeds} --trial {args.trial} --noise-deg {args.noise_deg}`. "
             "Goals: rotations <= 0.05 deg (p95), offset <= 0.5 ms, drift <= 2 ppm, <= 0.5 s per device and trial.", "",
             "| device timing | world deg p95 | body deg p95 | offset ms p95 | drift ppm p95 (identified) | drift identified | runtime s max | median |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for timing, r in rows.items():
        col = {k: np.array([x[k] for x in r]) for k in r[0]}
        ident = np.isfinite(col["drift_ppm"])
        drift_p95 = f"{np.percentile(col['drift_ppm'][ident], 95):.2f}" if ident.any() else "-"
        lines.append(f"| {timing} | {np.percentile(col['world_deg'], 95):.4f} | {np.percentile(col['body_deg'], 95):.4f} | "
                     f"{np.percentile(col['offset_ms'], 95):.3f} | {drift_p95} | {ident.sum()}/{len(ident)} | {col['runtime_s'].max():.2f} | {np.median(col['runtime_s']):.2f} |")
    lines += ["", f"Vicon gap samples per trial (median): {np.median([x['gaps'] for x in rows['ic3']]):.0f}", ""]
    text = "\n".join(lines)
    out = Path(__file__).resolve().parent / "results"
    out.mkdir(exist_ok=True)
    write_result(out / "sync_accuracy.md", text)
    if args.json:  # every seed's errors, to compare two versions at every percentile
        Path(args.json).write_text(json.dumps(rows, indent=1))
    print(text)


if __name__ == "__main__":
    main()
