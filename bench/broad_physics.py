"""Physics alignment on real data: the BROAD trials in data/broad, against the dataset's own alignment.

Run: python bench/broad_physics.py [--out bench/results]

BROAD's optical attitude is the IMU sensor frame's, in an ENU frame, synchronised and aligned by the
dataset's authors: its own alignment is q_body = identity, clock offset 0 and drift 0, and, for an
estimator in convention c, q_world = the fixed rotation from c into ENU (north along +y). Per trial
and filter (VQF 9D, the WB-3 EKF): how far the physics alignment lands from that, and the total /
heading / inclination RMSE over the ``movement`` samples with ``--method none`` (the dataset's
alignment), ``fast`` and ``physics``. BROAD declares no sensor latency: physics reports
``latency_not_declared`` and its clock offset includes the IMU's own delay.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.evaluate import evaluate
from imubench.loading import load_session
from imubench.score import score
from imubench.sync import Alignment

REPO = Path(__file__).resolve().parents[1]
FILTERS = ("vqf9d", "wb3")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    t0 = time.perf_counter()
    lines = ["# Physics alignment on BROAD (real data) against the dataset's own alignment", "",
             "`python bench/broad_physics.py`. Total / heading / inclination RMSE (deg) over the `movement` samples. "
             "`none`: the dataset's alignment (for an estimator outside ENU, its fixed convention rotation); `fast`: fitted; "
             "`physics`: from the raw sensors. Physics vs the dataset: world / body rotation (deg), clock offset (ms), drift (ppm).", "",
             "| trial | filter | none | fast | physics | physics vs dataset: world / body / offset / drift | physics flags |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    lines_diag = []
    for path in sorted((REPO / "data" / "broad").glob("*.hdf5")):
        session = load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True)
        for name in FILTERS:
            scores, physics = {}, None
            for method in ("none", "fast", "physics"):
                if method == "none":
                    attitude = evaluate(session, method="none", estimator=name).devices["imu"].attitude
                    # the dataset's alignment: the estimator's convention into ENU (north along +y), nothing else
                    conv = earth.convention_of(attitude.parent)
                    dataset = Alignment(rot.multiply(rot.conjugate(earth.q_world_earth("enu", 0.0)), earth.q_world_earth(conv, 0.0)),
                                        [1.0, 0, 0, 0], 0.0, 0.0, "dataset")
                    dev = score(session.reference, {"imu": attitude}, align="dataset", alignments={"imu": dataset}, mask="movement").devices["imu"]
                else:
                    dev = evaluate(session, method=method, estimator=name, mask="movement").devices["imu"]
                    if method == "physics":
                        physics = dev.alignment
                e = dev.errors
                scores[method] = f"{e.total_rmse_deg:.2f} / {e.heading_rmse_deg:.2f} / {e.inclination_rmse_deg:.2f}"
            vs = (f"{np.degrees(rot.angle_between(physics.q_world, dataset.q_world)):.2f} / {np.degrees(rot.angle_between(physics.q_body, dataset.q_body)):.2f} / "
                  f"{physics.offset_s * 1e3:+.2f} / {physics.drift_ppm:+.1f}")
            flags = ", ".join(f.split(":")[0] for f in physics.flags) or "-"
            lines.append(f"| {path.stem} | {name} | {scores['none']} | {scores['fast']} | {scores['physics']} | {vs} | {flags} |")
            print(lines[-1], flush=True)
            d = physics.diagnostics
            lines_diag.append(f"| {path.stem} | {name} | {d['field_heading_deg']:.2f} | {d['field_dip_deg']:.2f} | {d['field_strength_uT']:.1f} | "
                              f"{np.round(np.degrees(d['gyro_bias_rad_s']), 3).tolist()} | {d['gravity_to_vertical_deg']:.2f} | {d['gyro_to_mag_frame_deg']:.2f} | "
                              f"{d['gyro_saturated_samples']} |")
    lines += ["", "What physics measured (the field's heading from +x towards +y in the optical world: north along +y is 90 deg):", "",
              "| trial | filter | north deg | dip deg | field uT | gyro bias deg/s | gravity to vertical deg | gyro to mag frame deg | saturated gyro samples |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |", *lines_diag,
              "", f"({time.perf_counter() - t0:.0f} s.) Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0.", ""]
    text = "\n".join(lines)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "broad_physics.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
