"""GA+DTW's fitness at most 100 Hz (a deviation from the paper): its effect on accuracy and time.

    python bench/ga_dtw_rate.py [--seeds 3] [--vicon-rate 200]

Per seed: trial B simulated with the Vicon at ``--vicon-rate`` Hz; the device is the true L-frame
attitude in random frames (uniform on SO(3)) with 0.3 deg RMS noise on the InertiaCube3's
irregular host clock (offset within +-2 s, drift within +-100 ppm), as bench/sync_accuracy.py
makes it. GA+DTW (500 x 200, the same seed) runs with the fitness on every reference sample
(``max_rate_hz=None``, the paper) and at most 100 Hz (the default). Reported: the errors of
``q_world``, ``q_body`` and the clock offset against the truth, and the run time. Writes
bench/results/ga_dtw_rate.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from provenance import write_result
from sync_accuracy import device_stream  # a sibling script in bench/

from imubench.core import rotations as rot
from imubench.core.markers import to_attitude
from imubench.pipeline.evaluation import AlignOptions, Session, evaluate
from imubench.sim import load_trial, parse_overrides, simulate
from imubench.sync.ga_dtw import GaDtwSettings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--vicon-rate", type=float, default=200.0)
    args = ap.parse_args()
    rows = {None: [], 100.0: []}
    for seed in range(args.seeds):
        sim = simulate(load_trial("B", parse_overrides([f"vicon.rate_hz={args.vicon_rate}"])), seed)
        ref = to_attitude(sim.vicon)
        dev, q_world, q_body, offset, _ = device_stream(sim, "ic3", 0.3, np.random.default_rng(2000 + seed))
        for rate, found in rows.items():
            options = AlignOptions(settings=GaDtwSettings(max_rate_hz=rate))
            al = evaluate(Session(ref, {"device": dev}), method="ga-dtw", options=options).devices["device"].alignment
            found.append((np.degrees(rot.angle_between(al.q_world, q_world)), np.degrees(rot.angle_between(al.q_body, q_body)),
                               abs(al.offset_s - offset) * 1e3, al.runtime_s))
            print(seed, rate, found[-1], flush=True)
    lines = [f"# GA+DTW: fitness on every reference sample ({args.vicon_rate:g} Hz) or at most 100 Hz", "",
             (f"`python bench/ga_dtw_rate.py --seeds {args.seeds} --vicon-rate {args.vicon_rate:g}` (trial B, the InertiaCube3's "
              "timing, 0.3 deg noise, random frames and clock; 500 x 200, seed 0). Errors against the truth, per seed:"), "",
             "| fitness | seed | q_world deg | q_body deg | offset ms | runtime s |", "| --- | --- | --- | --- | --- | --- |"]
    for rate, r in rows.items():
        label = f"{args.vicon_rate:g} Hz (paper)" if rate is None else "<= 100 Hz (default)"
        lines += [f"| {label} | {k} | {w:.4f} | {b:.4f} | {o:.2f} | {t:.1f} |" for k, (w, b, o, t) in enumerate(r)]
    for rate, r in rows.items():
        a = np.array(r)
        label = f"{args.vicon_rate:g} Hz" if rate is None else "<= 100 Hz"
        lines.append(f"\n{label}: median q_world {np.median(a[:, 0]):.4f} deg, q_body {np.median(a[:, 1]):.4f} deg, offset "
                     f"{np.median(a[:, 2]):.2f} ms, runtime {np.median(a[:, 3]):.1f} s")
    text = "\n".join(lines) + "\n"
    write_result(Path(__file__).parent / "results" / "ga_dtw_rate.md", text)
    print(text)


if __name__ == "__main__":
    main()
