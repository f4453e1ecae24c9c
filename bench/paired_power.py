"""The paired test's level and power on the virtual lab, with compare's block rules (issue 40).

Run: python bench/paired_power.py [--seeds 30] [--duration 50] [--out bench/results]

Per seed, the virtual lab's trial (B: free rotation, 50 s or ``--duration``, the WB-3 at 200 Hz) is simulated once; its raw IMU is
copied twice with independent white noise added (gyro 0.003 rad/s, accelerometer 0.03 m/s^2, magnetometer 0.3 uT
per sample), and each estimator (VQF 9D, the WB-3 EKF) runs on each copy, scored on the
true alignment. Two copies of the same noise have the same expected RMS error: the test between them should call
either better in at most 5 % of the seeds at the 95 % level (its level), and its interval hold 0 in 95 % of them.
The second copy turned by a constant rotation that makes its RMS error 0.5 deg larger than its own is worse: how often
the test names the better run is its power. Each with
blocks of a tenth of the samples (compare's rule before), a fifth and a third, of 15 s, and Politis and White's block of the difference
of the squared errors (:func:`imubench.core.intervals.optimal_block`). Then the test across recordings (compare's
aggregate: a t interval over recordings, each one draw) on the same differences, the seeds taken five at a time as five
recordings. Writes paired_power.md and .json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from provenance import write_result

from imubench.cli.main import main as cli
from imubench.core.intervals import mean_t_interval, optimal_block
from imubench.measures.metrics import broad_errors_rad, paired_block, paired_rms_difference
from imubench.pipeline.evaluation import evaluate
from imubench.pipeline.loading import load_session

REPO = Path(__file__).resolve().parents[1]
ESTIMATORS = ("vqf9d", "wb3")
NOISE = {"gyr_rad_s": 0.003, "acc_m_s2": 0.03, "mag_uT": 0.3}
RULES = ("ten blocks", "five blocks", "three blocks", "blocks of 15 s", "Politis-White")
PARTS = {"ten blocks": 10, "five blocks": 5, "three blocks": 3}
SECONDS = {"blocks of 15 s": 15.0}
#: The gap the test should call (issue 40: 0.5 deg RMS on a 60 s trial in at least 80 % of seed pairs).
GAP_DEG = 0.5


def _errors(session, name: str, rng: np.random.Generator, scale: float):
    """The estimator on the trial's raw IMU with white noise of ``scale`` times :data:`NOISE` added: its scored times, total
    errors (deg) and the attitudes they are of."""
    imu = session.devices["wb3"]
    noisy = dataclasses.replace(imu, **{k: getattr(imu, k) + rng.normal(0.0, scale * s, getattr(imu, k).shape) for k, s in NOISE.items()})
    result = evaluate(dataclasses.replace(session, devices={"wb3": noisy}), method="truth", estimator=name)
    s = result.devices["wb3"].samples
    return s.t_s, np.degrees(broad_errors_rad(s.q_ref_wxyz, s.q_dev_wxyz).total), s.q_ref_wxyz, s.q_dev_wxyz


def _gap(q_ref: np.ndarray, q_dev: np.ndarray, gap_deg: float) -> np.ndarray:
    """The total errors of ``q_dev`` turned by the constant rotation about its x axis that makes their RMS ``gap_deg``
    more than its own: the same filter, but for a mounting error."""
    from scipy.optimize import brentq
    from scipy.spatial.transform import Rotation

    ref, dev = Rotation.from_quat(q_ref, scalar_first=True), Rotation.from_quat(q_dev, scalar_first=True)

    def errors(angle: float) -> np.ndarray:
        return np.degrees((ref.inv() * dev * Rotation.from_rotvec([angle, 0.0, 0.0])).magnitude())

    target = float(np.sqrt(np.mean(errors(0.0) ** 2))) + gap_deg
    angle = brentq(lambda x: float(np.sqrt(np.mean(errors(x) ** 2))) - target, 0.0, np.radians(90.0))
    return errors(angle)


def run(seeds: int, work: Path, duration_s: float) -> dict:
    rows = []
    for seed in range(seeds):
        folder = work / f"B-{seed}"
        assert cli(["-q", "simulate", "B", "--out", str(folder), "--seed", str(seed), "--set", f"duration_s={duration_s:g}"]) == 0
        session = load_session(folder, raw=True, only=["wb3"])
        for name in ESTIMATORS:
            runs = [_errors(session, name, np.random.default_rng([seed, k]), 1.0) for k in range(2)]
            t = runs[0][0]
            assert np.array_equal(t, runs[1][0])
            a, a2 = runs[0][1], runs[1][1]
            worse = _gap(*runs[1][2:], GAP_DEG)  # the second noise copy made 0.5 deg worse in RMS
            for rule in RULES:
                if rule in PARTS:  # compare's rule is ten: a tenth of the samples (at least 1 s)
                    block_null = block_alt = max(paired_block(t), -(-len(t) // PARTS[rule]))
                elif rule in SECONDS:
                    block_null = block_alt = min(len(t), int(round(SECONDS[rule] / float(np.median(np.diff(t))))))
                else:  # Politis and White's block of the difference of the squared errors, at most a tenth of the samples
                    block_null, block_alt = (int(max(1, min(round(optimal_block(y**2 - a**2)), len(t) // 10))) for y in (a2, worse))
                null = paired_rms_difference(a, a2, block=block_null, seed=seed)
                alt = paired_rms_difference(a, worse, block=block_alt, seed=seed)
                rows.append({"seed": seed, "estimator": name, "rule": rule, "n": len(t), "null_block": block_null,
                             "null_difference_deg": null.difference_deg,
                             "null_ci": list(null.ci_deg), "null_verdict": null.verdict, "alt_block": block_alt,
                             "alt_difference_deg": alt.difference_deg, "alt_ci": list(alt.ci_deg), "alt_verdict": alt.verdict})
        print(seed, flush=True)
    return {"rows": rows, "duration_s": duration_s}


def markdown(doc: dict, seconds: float) -> str:
    lines = ["# The paired test's level and power on the virtual lab", "",
             "`python bench/paired_power.py --seeds N`. " + __doc__.split("\n\n")[2].replace("\n", " "), "",
             "| estimator | block rule | block, samples (median) | null: a run called better | null: interval holds 0 | "
             "0.5 deg worse: RMS difference (median) | the worse run named (power) | its block (median) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    summary = {}
    for name in ESTIMATORS:
        for rule in RULES:
            rs = [r for r in doc["rows"] if r["estimator"] == name and r["rule"] == rule]
            called = sum(r["null_verdict"] in ("A better", "B better") for r in rs)
            holds = sum(r["null_ci"][0] <= 0.0 <= r["null_ci"][1] for r in rs)
            power = sum(r["alt_verdict"] == "A better" for r in rs)
            summary[f"{name} {rule}"] = {"called": called, "holds": holds, "power": power, "n": len(rs)}
            lines.append(f"| {name} | {rule} | {np.median([r['null_block'] for r in rs]):.0f} | {called} of {len(rs)} | "
                         f"{holds} of {len(rs)} ({holds / len(rs):.0%}) | {np.median([r['alt_difference_deg'] for r in rs]):.4f} deg | "
                         f"{power} of {len(rs)} ({power / len(rs):.0%}) | {np.median([r['alt_block'] for r in rs]):.0f} |")
    lines += ["", "Across recordings (compare's aggregate): the seeds five at a time as five recordings of one dataset, the t "
              "interval over them of the per-recording differences (95 %):", "",
              "| estimator | groups of five | null: interval holds 0 | 0.5 deg worse: the worse run named |", "| --- | --- | --- | --- |"]
    for name in ESTIMATORS:
        rs = [r for r in doc["rows"] if r["estimator"] == name and r["rule"] == RULES[0]]
        groups = [rs[k : k + 5] for k in range(0, len(rs) - 4, 5)]
        null = [mean_t_interval(np.array([r["null_difference_deg"] for r in g]), 0.95) for g in groups]
        alt = [mean_t_interval(np.array([r["alt_difference_deg"] for r in g]), 0.95) for g in groups]
        holds = sum(lo <= 0.0 <= hi for _, lo, hi in null)
        called = sum(lo > 0.0 for _, lo, hi in alt)
        summary[f"{name} across"] = {"holds": holds, "called": called, "groups": len(groups)}
        lines.append(f"| {name} | {len(groups)} | {holds} of {len(groups)} | {called} of {len(groups)} |")
    doc["summary"] = summary
    lines += ["", f"Each seed's run has {doc['rows'][0]['n']} samples ({doc['duration_s']:g} s at 200 Hz). ({seconds:.0f} s.)"]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--duration", type=float, default=50.0, help="the trial's length, seconds (B is 50 s)")
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = ap.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        doc = run(args.seeds, Path(tmp), args.duration)
    text = markdown(doc, time.perf_counter() - start)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = "paired_power" if args.duration == 50.0 else f"paired_power_{args.duration:g}s"
    write_result(args.out / f"{stem}.md", text)
    (args.out / f"{stem}.json").write_text(json.dumps(doc, indent=1) + "\n")
    print(text)


if __name__ == "__main__":
    main()
