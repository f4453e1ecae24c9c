"""The WB-3 EKF's consistency: the NEES of its stated attitude covariance, on the virtual lab and on BROAD (issue 25).

    python bench/nees_wb3.py

The WB-3 EKF states the covariance of its attitude error (``AttitudeSeries.cov_rad2``); a score reads its NEES
(:func:`imubench.measures.metrics.nees`: 3 on average if the covariance is right). Here, with the defaults and with the
parameters ``imubench tune examples/tune.toml`` picked (bench/results/tune_wb3.md): on trials A-D (seeds 0
and 1) against the truth (the true clock and alignment: nothing fitted), and on the four BROAD trials in
data/broad against the dataset's own alignment (``--method none``, on the corrected clock) over ``movement``.
Writes bench/results/nees_wb3.md.
"""

from __future__ import annotations

import time
from pathlib import Path

from provenance import write_result

from imubench.io import broad
from imubench.pipeline.evaluation import Session, evaluate
from imubench.pipeline.loading import load_session
from imubench.sim import load_trial, simulate

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "bench" / "results" / "nees_wb3.md"
SETTINGS = {"defaults": {}, "tuned (TAGP)": {"acc_var_floor_g2": 0.01, "mag_var": 0.01}}


def recordings():
    for trial in "ABCD":
        for seed in (0, 1):
            yield f"{trial} seed {seed}", Session.from_simulation(simulate(load_trial(trial), seed), ("wb3",)), "truth", None, "wb3"
    for path in sorted((REPO / "data" / "broad").glob("*.hdf5")):
        session = load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True,
                               reference_delay_s=broad.OPTICAL_DELAY_S)
        yield f"BROAD {path.stem}", session, "none", "movement", "imu"


def main() -> None:
    start = time.perf_counter()
    lines = []
    counts = {k: {} for k in SETTINGS}
    means: dict[tuple[str, str], list[float]] = {}
    for name, session, method, mask, device in recordings():
        cells = [name]
        for label, params in SETTINGS.items():
            dev = evaluate(session, method=method, estimator="wb3", params=params, mask=mask).devices[device]
            errors = dev.true_errors if method == "truth" and dev.true_errors is not None else dev.errors
            c = errors.consistency
            counts[label][c.verdict] = counts[label].get(c.verdict, 0) + 1
            means.setdefault((label, "BROAD" if name.startswith("BROAD") else "lab"), []).append(c.mean_nees)
            cells += [f"{errors.total_rmse_deg:.2f}", f"{c.mean_nees:.1f} [{c.ci[0]:.1f}, {c.ci[1]:.1f}]", f"{c.fraction_outside:.0%}", c.verdict]
        lines.append("| " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    wall = time.perf_counter() - start
    head = ["# The WB-3 EKF's NEES", "",
            f"`python bench/nees_wb3.py` ({wall:.0f} s on this 2-core machine). The mean NEES of the WB-3 EKF's stated attitude "
            "covariance over the scored samples (3 if the covariance is right) with its 95 % interval (a t interval on the log of a "
            "moving-block bootstrap's draws, ten blocks), the share of samples outside the chi-square 95 % bounds (5 % if right), and the verdict. "
            "Trials A-D against their truth (nothing fitted); BROAD against the dataset's alignment over `movement`. "
            "Tuned: acc_var_floor_g2 = 0.01, mag_var = 0.01 (bench/results/tune_wb3.md).", "",
            "| recording | defaults: total RMSE (deg) | mean NEES | outside | verdict | tuned: total RMSE (deg) | mean NEES | outside | verdict |",
            "| --- " * 9 + "|"]
    tail = ["", "Verdicts: " + "; ".join(f"{k}: " + ", ".join(f"{v} {n}" for v, n in sorted(c.items())) for k, c in counts.items()), ""]
    tail += [f"Mean NEES, {label}: trials A-D {min(means[(label, 'lab')]):.1f} to {max(means[(label, 'lab')]):.1f}, "
             f"BROAD {min(means[(label, 'BROAD')]):.1f} to {max(means[(label, 'BROAD')]):.1f}." for label in SETTINGS]
    write_result(RESULTS, "\n".join(head + lines + tail) + "\n")
    print("\n".join(tail))


if __name__ == "__main__":
    main()
