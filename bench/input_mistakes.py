"""Gross input mistakes and jittered stamps on a real recording (BROAD 02): what each method makes of them.

Run: python bench/input_mistakes.py [--out bench/results]

1. The mistakes a user makes with files (the reference's quaternions in x, y, z, w order or conjugated, the
   gyro's x and y swapped or its z flipped; for an attitude-only pair, either stream reordered or
   conjugated), each scored with every method (VQF 9D, ``movement``): the status and the first reason,
   and the score it would have given. The goal (issue 22): no plausible score with status ok.
2. The same log with host-stamp jitter (0.3 ms, 1-sigma, on a 3.5 ms interval) through the fixed-rate
   filters, against the same log with regular stamps: the goal is within 0.01 deg.

Writes input_mistakes.md. Data: BROAD (Laidig et al., Data 6(7):72, 2021, CC BY 4.0).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from provenance import write_result

from imubench import estimators
from imubench.core import rotations as rot
from imubench.io import broad
from imubench.pipeline.evaluation import Session, evaluate

REPO = Path(__file__).resolve().parents[1]
TRIAL = REPO / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"


def _reason(dev) -> str:
    reasons = [r.split(":")[0] for r in (dev.alignment.failure if dev.alignment is not None else ())]
    return ", ".join(dict.fromkeys(r for r in reasons if r != "fix")) or "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    t0 = time.perf_counter()
    rec = broad.read(TRIAL)
    ref, imu = rec.streams["optical"], rec.streams["imu"]
    q, g = ref.q_wxyz, imu.gyr_rad_s
    raw_cases = {
        "as recorded": (ref, imu),
        "reference x, y, z, w": (dataclasses.replace(ref, q_wxyz=q[:, [1, 2, 3, 0]]), imu),
        "reference conjugated": (dataclasses.replace(ref, q_wxyz=rot.conjugate(q)), imu),
        "gyro x and y swapped": (ref, dataclasses.replace(imu, gyr_rad_s=g[:, [1, 0, 2]])),
        "gyro z flipped": (ref, dataclasses.replace(imu, gyr_rad_s=g * [1, 1, -1])),
    }
    lines = ["# Gross input mistakes and jittered stamps on BROAD 02", "",
             "`python bench/input_mistakes.py`. VQF 9D, `movement` samples; the score each method gave (deg), its status and why.", "",
             "## Raw IMU device (the gyro checks the reference)", "",
             "| input | none | fast | physics |", "| --- | --- | --- | --- |"]
    for name, (r, i) in raw_cases.items():
        cells = []
        for method in ("none", "fast", "physics"):
            dev = evaluate(Session(r, {"imu": i}), method=method, estimator="vqf9d", mask="movement").devices["imu"]
            cells.append(f"{dev.errors.total_rmse_deg:.2f} {dev.status} ({_reason(dev)})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
        print(name, cells, flush=True)
    att = estimators.estimate(imu, "vqf9d")
    lines += ["", "## Attitudes only (no gyro: the fast method refits the common mistakes)", "",
              "| input | fast |", "| --- | --- |"]
    for name, (r, d) in {"as recorded": (ref, att), "reference x, y, z, w": (dataclasses.replace(ref, q_wxyz=q[:, [1, 2, 3, 0]]), att),
                         "reference conjugated": (dataclasses.replace(ref, q_wxyz=rot.conjugate(q)), att),
                         "device x, y, z, w": (ref, dataclasses.replace(att, q_wxyz=att.q_wxyz[:, [1, 2, 3, 0]]))}.items():
        start = time.perf_counter()
        dev = evaluate(Session(r, {"imu": d}), method="fast", mask="movement").devices["imu"]
        lines.append(f"| {name} | {dev.errors.total_rmse_deg:.2f} {dev.status} ({_reason(dev)}; {time.perf_counter() - start:.2f} s) |")
    jittered = dataclasses.replace(imu, t_s=imu.t_s + np.random.default_rng(0).normal(0.0, 3e-4, len(imu.t_s)))
    lines += ["", "## Host-stamp jitter, 0.3 ms (1-sigma) on 3.5 ms, fixed-rate filters (method none)", "",
              "| filter | regular stamps | jittered stamps | difference | rate it ran at |", "| --- | --- | --- | --- | --- |"]
    for name in ("vqf9d", "madgwick", "mahony", "imufusion"):
        a = evaluate(Session(ref, {"imu": imu}), method="none", estimator=name, mask="movement").devices["imu"]
        b = evaluate(Session(ref, {"imu": jittered}), method="none", estimator=name, mask="movement").devices["imu"]
        note = b.attitude.source.rsplit("(run at ", 1)[-1].split(",")[0] if "(run at " in b.attitude.source else "-"
        lines.append(f"| {name} | {a.errors.total_rmse_deg:.4f} | {b.errors.total_rmse_deg:.4f} | "
                     f"{b.errors.total_rmse_deg - a.errors.total_rmse_deg:+.4f} | {note} |")
    lines += ["", f"({time.perf_counter() - t0:.0f} s.) Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0."]
    text = "\n".join(lines) + "\n"
    write_result(args.out / "input_mistakes.md", text)
    print(text)


if __name__ == "__main__":
    main()
