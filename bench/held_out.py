"""Held-out scoring (``--fit-on``) against the truth: does fitting on part of a recording stop the fit absorbing the
device's mean error? (docs/sync.md says it does not.)

    python bench/held_out.py --seeds 5

Per trial A-D and seed, the WB-3 EKF scored with the fast method fitted on the first half of the reference's
span only: the held-out half's total RMSE and the in-sample half's, against the true error of the same held-out
samples (the true clock and alignment). Writes bench/results/held_out.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from provenance import write_result

from imubench.measures.metrics import attitude_errors
from imubench.pipeline.evaluation import AlignOptions, evaluate
from imubench.pipeline.session import Session
from imubench.sim import load_trial, simulate

RESULTS = Path(__file__).parent / "results" / "held_out.md"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    start = time.perf_counter()
    rows = []
    for trial in "ABCD":
        for seed in range(args.seeds):
            session = Session.from_simulation(simulate(load_trial(trial), seed), ("wb3",))
            t = session.reference.t_s
            half = float(t[0] + 0.5 * (t[-1] - t[0]))
            dev = evaluate(session, method="fast", estimator="wb3", options=AlignOptions(fit_on=[(float(t[0]), half)])).devices["wb3"]
            cv = dev.cross_validation
            true = dev.true_samples
            held = true.t_s > half
            true_held = attitude_errors(true.q_ref_wxyz[held], true.q_dev_wxyz[held]).total_rmse_deg
            rows.append((trial, seed, cv.in_sample.total_rmse_deg, cv.held_out.total_rmse_deg, true_held))
            print(rows[-1], flush=True)
    lines = ["# Held-out scoring against the truth", "",
             f"`python bench/held_out.py --seeds {args.seeds}` ({time.perf_counter() - start:.0f} s): the WB-3 EKF, the fast method fitted on the "
             "first half of each recording (`--fit-on`); total RMSE (deg) of the in-sample and held-out halves, and the true error "
             "of the held-out half (true clock and alignment). Means over the seeds; `under` counts the seeds whose held-out score "
             "is below the held-out half's true error.", "",
             "| trial | in-sample | held-out | true (held-out half) | under |", "| --- | --- | --- | --- | --- |"]
    for trial in "ABCD":
        rs = [r for r in rows if r[0] == trial]
        lines.append(f"| {trial} | {np.mean([r[2] for r in rs]):.2f} | {np.mean([r[3] for r in rs]):.2f} | {np.mean([r[4] for r in rs]):.2f} | "
                     f"{sum(r[3] < r[4] for r in rs)} of {len(rs)} |")
    under = sum(r[3] < r[4] for r in rows)
    lines += ["", f"Held-out below the truth on {under} of {len(rows)} recordings."]
    write_result(RESULTS, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
