"""Accuracy of markers -> attitude: the paper's three-marker eq. 1-3 vs the least-squares fit.

Run: python bench/markers_accuracy.py [--seeds 20] [--frames 10000] [--noise-mm 0.1]

An L-frame (V0 corner, V3 at 0.35 m on x, V2 at 0.25 m on y, V1 off the arms) in uniformly
random orientations; each marker coordinate gets white noise of the given standard deviation
(Vicon's stated accuracy is better than 0.1 mm). For the fit, the layout is measured from the
same noisy recording (estimate_layout), as a user would, and also given exactly.
Prints the RMS and 95th percentile of the attitude error, degrees, and writes them to
bench/results/markers_accuracy.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from provenance import write_result
from scipy.spatial.transform import Rotation

from imubench.core import markers
from imubench.core import rotations as rot
from imubench.core.series import MarkerSeries

LAYOUT = {"V0": [0.0, 0.0, 0.0], "V1": [0.12, 0.09, 0.0], "V2": [0.0, 0.25, 0.0], "V3": [0.35, 0.0, 0.0]}


def trial(seed: int, frames: int, noise_m: float) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = Rotation.random(frames, random_state=rng).as_quat(scalar_first=True)
    body = np.array(list(LAYOUT.values()))
    pos = rng.uniform(-1, 1, (frames, 3)) + [0, 0, 1.2]
    pts = pos[:, None] + rot.rotate(q[:, None], body[None]) + rng.normal(0, noise_m, (frames, 4, 3))
    m = MarkerSeries(np.arange(frames) / 100.0, pts, tuple(LAYOUT))
    return {
        "three-marker (eq. 1-3)": rot.angle_between(markers.three_marker_attitude(m).q_wxyz, q),
        "fit, layout measured": rot.angle_between(markers.fit_attitude(m).q_wxyz, q),
        "fit, layout known": rot.angle_between(markers.fit_attitude(m, LAYOUT).q_wxyz, q),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--frames", type=int, default=10_000)
    ap.add_argument("--noise-mm", type=float, default=0.1)
    args = ap.parse_args()
    errs: dict[str, list[np.ndarray]] = {}
    for seed in range(args.seeds):
        for k, v in trial(seed, args.frames, args.noise_mm * 1e-3).items():
            errs.setdefault(k, []).append(np.degrees(v))
    lines = ["# Markers to attitude: the paper's three markers against the least-squares fit", "",
             f"`python bench/markers_accuracy.py --seeds {args.seeds} --frames {args.frames} --noise-mm {args.noise_mm:g}`: "
             f"{args.seeds} seeds x {args.frames} frames of a 4-marker L-frame in uniformly random orientations, marker noise "
             f"{args.noise_mm:g} mm per coordinate. The attitude error against the truth, degrees.", "",
             "| method | RMS deg | p95 deg |", "| --- | --- | --- |"]
    rms = {}
    for k, v in errs.items():
        e = np.concatenate(v)
        rms[k] = np.sqrt(np.mean(e**2))
        lines.append(f"| {k} | {rms[k]:.4f} | {np.percentile(e, 95):.4f} |")
    base = rms["three-marker (eq. 1-3)"]
    lines += [""] + [f"{k}: RMS error {100 * (1 - rms[k] / base):.0f} % lower than the three-marker method." for k in list(rms)[1:]]
    text = "\n".join(lines) + "\n"
    write_result(Path(__file__).parent / "results" / "markers_accuracy.md", text)
    print(text)


if __name__ == "__main__":
    main()
