"""What each GA+DTW design choice costs: band width (accuracy and time) and full DTW (time).

Run: python bench/ga_dtw_choices.py [--seeds 2]

On trial B with an ideal device (true attitude, 0.5 deg noise, InertiaCube3 timing) GA+DTW
runs with Sakoe-Chiba bands of 0.25, 0.5 and 1 s; one evaluation of the full (unbanded)
DTW with dtaidistance, and of the banded one with dtaidistance and with imubench's kernel,
is timed at N = 10,000 and scaled to the GA's 50,500 evaluations. Prints and writes
bench/results/ga_dtw_choices.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from dtaidistance import dtw_ndim
from provenance import write_result
from scipy.spatial.transform import Rotation
from sync_accuracy import device_stream  # a sibling script in bench/

from imubench.core import rotations as rot
from imubench.core.markers import to_attitude
from imubench.pipeline.evaluation import AlignOptions, Session, evaluate
from imubench.sim import load_trial, simulate
from imubench.sync.dtw_kernel import batch_fitness
from imubench.sync.ga_dtw import GaDtwSettings

EVALUATIONS = 50_500


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    args = parser.parse_args()
    start = time.perf_counter()
    lines = ["| band s | world deg (mean) | body deg (mean) | offset ms (mean abs) | runtime s (mean) |", "| --- | --- | --- | --- | --- |"]
    print("\n".join(lines))
    cases = []
    for seed in range(args.seeds):
        sim = simulate(load_trial("B"), seed)
        dev, qw, qb, offset, _ = device_stream(sim, "ic3", 0.5, np.random.default_rng(seed))
        cases.append((to_attitude(sim.vicon), dev, qw, qb, offset))
    for band_s in (0.25, 0.5, 1.0):
        res = []
        for ref, dev, qw, qb, offset in cases:
            options = AlignOptions(settings=GaDtwSettings(band_s=band_s))
            al = evaluate(Session(ref, {"device": dev}), method="ga-dtw", options=options).devices["device"].alignment
            res.append((np.degrees(rot.angle_between(al.q_world, qw)), np.degrees(rot.angle_between(al.q_body, qb)), abs(al.offset_s - offset) * 1e3, al.runtime_s))
        r = np.array(res)
        lines.append(f"| {band_s} | {r[:, 0].mean():.3f} | {r[:, 1].mean():.3f} | {r[:, 2].mean():.2f} | {r[:, 3].mean():.1f} |")
        print(lines[-1], flush=True)
    t = np.arange(10_000) / 100
    a = rot.from_rotvec(np.column_stack([np.sin(0.5 * t), np.cos(0.3 * t), 0.2 * t]))
    b = rot.multiply(a, rot.from_rotvec(np.full((len(t), 3), 0.01)))
    t0 = time.perf_counter()
    dtw_ndim.distance(a, b, use_c=True)
    full = time.perf_counter() - t0
    t0 = time.perf_counter()
    dtw_ndim.distance(a, b, window=51, use_c=True)
    banded = time.perf_counter() - t0
    A = Rotation.random(512, random_state=1).as_quat(scalar_first=True)
    batch_fitness(a[:100], b[:100], A[:16], A[:16], 5)
    t0 = time.perf_counter()
    batch_fitness(a, b, A, A, 50)
    kernel = (time.perf_counter() - t0) / 512
    lines += ["", "| one evaluation at N = 10,000 | seconds | x 50,500 evaluations |", "| --- | --- | --- |"]
    for name, s in (("dtaidistance, full DTW (one core)", full), ("dtaidistance, band +-50 (one core)", banded), ("imubench kernel, band +-50 (both cores, batched)", kernel)):
        lines.append(f"| {name} | {s:.4f} | {s * EVALUATIONS / 3600:.2f} h |" if s * EVALUATIONS > 3600 else f"| {name} | {s:.4f} | {s * EVALUATIONS:.0f} s |")
    head = ["# What the GA+DTW design choices cost", "",
            f"`python bench/ga_dtw_choices.py --seeds {args.seeds}` ({time.perf_counter() - start:.0f} s on this 2-core machine): trial B, an "
            "ideal device (the true attitude, 0.5 deg noise) with the InertiaCube3's timing, GA+DTW at 500 x 200 with each band; "
            "the errors against the truth, means over the seeds.", ""]
    text = "\n".join(head + lines) + "\n"
    write_result(Path(__file__).parent / "results" / "ga_dtw_choices.md", text)
    print("\n".join(lines[lines.index("") :]))


if __name__ == "__main__":
    main()
