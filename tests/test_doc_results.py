"""The documents' benchmark figures are the result files' (bench/results): a benchmark re-run that moves
a figure fails here until the README, the tutorial and docs say the new one.

Each claim names a document and the words around its figures, and the result file and the words around
the same figures there; each figure as the document writes it (the result file's rounded to its digits)."""

import re
from decimal import ROUND_HALF_DOWN, ROUND_HALF_UP, Decimal

import pytest
from conftest import REPO

RESULTS = REPO / "bench" / "results"

#: the result files' words that more than one document quotes
COVERAGE = r"\| rig \(absolute\) \| (\d+)% of \d+ \| (\d+)% of \d+ \| (\d+)% of \d+ \|"
LOWER_BOUND = r"\| fast \(fitted\) \| (\d+)% of (\d+) \| (\d+)% of (\d+) \|"
EKF_KERNEL = r"\| WB-3 EKF kernel, us/sample \(trial A, 20,000 samples\) \| ([\d.]+) \| [\d.]+ \| <= 1.0 \| VQF ([\d.]+) us/sample \|"
GA_OWN = (r"\| GA\+DTW trial A as simulated \(seed 0\), the WB-3 EKF's attitudes, runtime_s \| ([\d.]+) \|[^\n]*\n"
          r"\| GA\+DTW trial A as simulated \(seed 0\), the InertiaCube3's, runtime_s \| ([\d.]+) \|")
GA_DTW_A = r"\| GA\+DTW trial A \(10001 samples, 500 x 200\), runtime_s \| ([\d.]+) \|"
PAPER_BOTH = r"\| imubench paper --method both \(whole process\) \| ([\d.]+) \|"
PAPER_FAST = r"\| imubench paper --method fast \(whole process\) \| ([\d.]+) \|"
BROAD_RIG = r"Rig: ([-+][\d.]+) to ([-+][\d.]+) deg from the dataset's score"
BROAD_RANGES = (r"the rig's clock ([\d.]+)-([\d.]+) ms from the corrected one; q_body ([\d.]+)-([\d.]+) deg from the dataset's; "
                r"`mag_delay` ([\d.]+)-([\d.]+) ms, on trials 02, 07 \(and ([\d.]+) ms on 30, which failed\)")
LAB_RIG = r"The rig against the truth: ([-+][\d.]+) to ([-+][\d.]+) deg"
MARKERS = (r"\| three-marker \(eq. 1-3\) \| ([\d.]+) \| ([\d.]+) \|\n\| fit, layout measured \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?"
           r"fit, layout measured: RMS error (\d+) % lower")
NEES_DEFAULTS = r"Mean NEES, defaults: trials A-D ([\d.]+) to ([\d.]+), BROAD ([\d.]+) to ([\d.]+)\."
SYNC_ACCURACY = r"\| ic3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| 20/20 \| ([\d.]+) \| [\d.]+ \|\n\| wb3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| 20/20 \| ([\d.]+) \|"
BROAD_PHYSICS = r"\| 02 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \+- ([\d.]+) \| ([-+][\d.]+) \| ([\d.]+) \|\n\| 07 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \+- ([\d.]+) \| ([-+][\d.]+) \| ([\d.]+) \|"
FAST_HIDES = r"\| A \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| A \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| B \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| C \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\n\| D \| vqf9d \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / "
PHYSICS_TRUTH = r"\| A \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| A \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| B \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| B \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| C \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| C \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| D \| wb3 \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|[^\n]*\n\| D \| vqf9d \| [^|]*\| [^|]*\| ([\d.]+) / [\d.]+ \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) / [\d.]+ \| ([\d.]+) / [\d.]+ \| (\d+) % / (\d+) % / (\d+) % \|[^|]*\| ([\d.]+) \|"
SINGLE_AXIS = r"\| A \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| A \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| C \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| C \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| D \| wb3 \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)[\s\S]*?\| D \| vqf9d \| ([\d.]+) / [^\n]*field_axis_unobservable \((\d+)\), magnetic_field_unusable \((\d+)\)"
HELD_OUT = r"\| A \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| B \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| C \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[^\n]*\n\| D \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|"
ACCEPTANCE = r"\| `{}` \| [^|]* \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of \d+ \| ([\d.]+)-([\d.]+)[^|]*\| (\d+) of (\d+) \|"  # a row of acceptance_margins.md, by its test's name

PYTEST_SPEED = r"\| test_speed_{}(?:\[[^]]*\])? \| \d+ \| [\d.]+ m?s \| ([\d.]+) m?s \|"
PER_SAMPLE = r"\| test_speed_estimators.py::test_{} \| [^\n]*\| ([\d.]+) us \|"
BODY_DEFINITION = (r"\| BROAD, the dataset's q_body \| (\d+) \|[^\n]* \| (\d+) of \d+ \(\d+%\) \|\n\| BROAD, the fast method's \| (\d+) \|[^\n]* \| "
                   r"(\d+) of \d+ \(\d+%\) \|\n\| virtual lab [^|]*\| (\d+) \| ([\d.]+) \(([\d.]+)-([\d.]+)\) \|(?: [^|]*\|){3} \d+ of \d+ \((\d+)%\) \|")
KNOWN = r"\| {} \([^|]*\| {}[^|]*\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|"


CLAIMS = [  # (what, document, its words, result file, its words[, order]): each regex captures the same figures (in order)
    ("interval coverage", "README.md",
     r"the\s+true error on (\d+) % of the rig's cells \(at nominal 90 and 99 %: (\d+) and (\d+) % of the rig's cells\)",
     "interval_coverage.md", COVERAGE, (1, 0, 2)),
    ("interval coverage", "docs/tutorial.md", r"over 20 seeds: (\d+) % of the rig's cells, against", "interval_coverage.md",
     r"\| rig \(absolute\) \| \d+% of \d+ \| (\d+)% of \d+ \|"),
    ("fitted lower bounds", "README.md", r"above the fitted total on (\d+) % of (\d+) cells, and above its roll, pitch and yaw on (\d+) % of (\d+)",
     "interval_coverage.md", LOWER_BOUND),
    ("GA+DTW lower bounds", "docs/results.md", r"at or above their totals on (\d+) % and (\d+) %\s+of (\d+) cells, above their roll, pitch and yaw on "
     r"(\d+) % and (\d+) % of (\d+)", "interval_coverage_both.md",
     r"\| GA\+DTW \(fitted\) \| (\d+)% of (\d+) \| (\d+)% of (\d+) \|\n\| paper-style: along the DTW warp \| (\d+)% of \d+ \| (\d+)% of \d+ \|",
     (0, 4, 1, 2, 5, 3)),
    ("fitted lower bounds", "docs/tutorial.md", r"at or above the fitted total on\s+(\d+) % of the cells", "interval_coverage.md",
     r"\| fast \(fitted\) \| (\d+)% of \d+ \|"),
    ("BROAD physics", "docs/results.md", r"physics: (\d+) of (\d+) pass, within ([\d.]+) deg of the dataset's score",
     "real_validity.md", r"Physics: (\d+) of (\d+) runs pass, all within ([\d.]+) deg of the dataset's score"),
    ("NEES coverage", "docs/results.md", r"ten blocks: ([\d.]+) % and ([\d.]+) % coverage at nominal 95 % on independent and correlated errors, "
     r"([\d,]+) recordings each", "known_answers.md",
     KNOWN.format("NEES", "independent") + r"\n" + KNOWN.format("NEES", "AR\\(1\\) errors"), (1, 3, 0)),
    ("paired coverage", "docs/results.md", r"holds the truth in ([\d.]+) and\s+([\d.]+) % of ([\d,]+) recordings", "known_answers.md",
     KNOWN.format("paired RMS difference", "AR\\(1\\), 3,000 samples, correlation 10") + r"\n"
     + KNOWN.format("paired RMS difference", "AR\\(1\\), 3,000 samples, correlation 50"), (1, 3, 0)),
    ("drift coverage", "docs/results.md", r"under a block: ([\d.]+) % of ([\d,]+) known recordings", "known_answers.md",
     KNOWN.format("heading drift rate", "0.3 deg/min"), (1, 0)),
    ("simulate and write trial A", "docs/results.md", r"library call \| ([\d.]+) ms \(median of 3", "pytest_speed.md",
     PYTEST_SPEED.format("sim.py::test_simulate_and_write_trial_a")),
    ("core speeds", "docs/results.md", r"a BROAD trial read \| ([\d.]+) ms, ([\d.]+) ms, ([\d.]+) ms, ([\d.]+) ms, ([\d.]+) ms; ([\d.]+) ms",
     "pytest_speed.md", r"[^\n]*\n".join(PYTEST_SPEED.format("core.py::test_" + t) for t in
                                   ("three_marker_attitude_10k", "fit_attitude_10k", "slerp_irregular_to_10k", "metrics_10k",
                                    "read_vicon_csv_10k", "read_broad_trial"))),
    ("estimator speeds", "docs/estimators.md", r"kernel ([\d.]+) us \(4,000x real time at 200 Hz\), filterpy reference ([\d.]+) us, vqf ([\d.]+) us, "
     r"imufusion\s+([\d.]+) us", "pytest_speed.md",
     r"\n".join(PER_SAMPLE.format(t) for t in ("wb3_kernel", "wb3_filterpy_reference", r"baseline\[vqf9d\]", r"baseline\[imufusion\]"))),
    ("the BROAD audit", "docs/results.md", r"offset ([-\d.]+) \+- ([\d.]+) ms \(1/240 s = 4.17\), spread ([\d.]+) ms; \"differs\" on all four",
     "audit_broad.md", r"- offset: ([-\d.]+) \+- ([\d.]+) ms \(weighted mean over 4 recording\(s\), spread ([\d.]+)\); the dataset's claim differs on 4"),
    ("the BROAD audit", "docs/results.md", r"`imubench audit data/broad`, ([\d.]+) s;", "audit_broad.md", r"--out DIR`, ([\d.]+) s as a whole process"),
    ("the BROAD audit", "docs/sync.md", r"measures it per recording: ([-\d.]+) ms \+- ([\d.]+)\s+\(weighted mean of the four; spread ([\d.]+) ms\)",
     "audit_broad.md", r"- offset: ([-\d.]+) \+- ([\d.]+) ms \(weighted mean over 4 recording\(s\), spread ([\d.]+)\)"),
    ("the hour's simulate", "docs/virtual_lab.md", r"simulates in ([\d.]+) s with a peak of (\d+) MB \((\d+) MB summed", "hour.md",
     r"\| `imubench simulate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|"),
    ("the hour's simulate at 1 kHz", "docs/virtual_lab.md", r"at 1 kHz, (\d+) MB \(bench", "hour_wb3_1000hz.md",
     r"\| `imubench simulate [^|]*\| [\d.]+ \| (\d+) \|"),
    ("motion scale", "docs/virtual_lab.md", r"over 1 on only ([\d.]+) / ([\d.]+) / ([\d.]+) % of seeds of A, C\s+and D \(([\d.]+) % of\s+`pitch90`\) "
     r"and at most ([\d.]+) over", "simulate_seeds.md",
     r"\| A \| \d+ \| 0 \|  \| ([\d.]+)% \|[^\n]*\n\| B [^\n]*\n\| C \| \d+ \| 0 \|  \| ([\d.]+)% \| ([\d.]+) \|\n\| D \| \d+ \| 0 \|  \| ([\d.]+)% \|"
     r"[^\n]*\n\| pitch90 \| \d+ \| 0 \|  \| ([\d.]+)% \|", (0, 1, 3, 4, 2)),
    ("the fast method's drift", "docs/results.md", r"the drift goal \(2 ppm\) is missed: (\d+)-(\d+) ppm", "sync_accuracy.md", SYNC_ACCURACY, (8, 3)),
    ("physics and the rig", "docs/results.md", r"the WB-3 with a rig ([\d.]+)-([\d.]+) deg from the truth \(goal 0.1\), q_body on trial B [\d.]+ deg p95 "
     r"\(goal 0.6\); short: the InertiaCube3 with a rig ([\d.]+)-([\d.]+) deg", "sync_physics.md",
     r"\| A \| wb3 \| ([\d.]+) / [^\n]*\n\| A \| InertiaCube3 model \| [\d.]+ /[^\n]*\n[^\n]*\n\| C \| wb3 \| [\d.]+ /[^\n]*\n"
     r"\| C \| InertiaCube3 model \| ([\d.]+) /[^\n]*\n[^\n]*\n\| D \| wb3 \| ([\d.]+) /[^\n]*\n\| D \| InertiaCube3 model \| ([\d.]+) /", (0, 2, 1, 3)),
    ("physics' q_body on trial B", "docs/results.md", r"q_body on trial B ([\d.]+) deg p95 \(goal 0.6\)", "sync_physics.md",
     r"\| B \| wb3 \| [^|]*\|[^|]*\|[^|]*\|[^|]*\|[^|]*\|[^|]*\| ([\d.]+) / [\d.]+ \|"),
    ("jittered stamps", "docs/results.md", r"jittered within ([\d.]+) deg of regular stamps", "input_mistakes.md", r"\| vqf9d \| [\d.]+ \| [\d.]+ \| \+([\d.]+) \|"),
    ("the input mistakes' time", "docs/results.md", r"`python bench/input_mistakes.py` \((\d+) s\)", "input_mistakes.md", r"\((\d+) s\.\) Data"),
    ("the real-data validity's time", "docs/results.md", r"`python bench/real_validity.py` \((\d+) s\)", "real_validity.md", r"\((\d+) s\.\) Data"),
    ("the GA+DTW fitness rate", "docs/results.md", r"\(median ([\d.]+) deg against\s+([\d.]+) deg\) and the offset ([\d.]+) ms either way, with one seed of three at\s+"
     r"([\d.]+) ms against ([\d.]+) ms", "ga_dtw_rate.md",
     r"\| 200 Hz \(paper\) \| 0 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|[\s\S]*?\| <= 100 Hz \(default\) \| 0 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|[\s\S]*?"
     r"200 Hz: median q_world ([\d.]+) deg, q_body [\d.]+ deg, offset ([\d.]+) ms[\s\S]*?<= 100 Hz: median q_world ([\d.]+) deg, q_body [\d.]+ deg, offset ([\d.]+) ms",
     (4, 2, 3, 1, 0)),
    ("the main job's time", "README.md", r"The main job \(([\d.]+) s after the install, and `--method both` ([\d.]+) s, bench/results/speed_table.md", "speed_table.md",
     PAPER_FAST + r"[^\n]*\n" + PAPER_BOTH),
    ("the hour's score", "docs/results.md", r"the hour's score \(([\d.]+) s, goal 10 s\)", "hour.md", r"\| `imubench score [^|]*\| ([\d.]+) \|"),
    ("BROAD physics' field", "docs/sync.md", r"magnetic north at ([\d.]+) / ([\d.]+) deg \(the dataset's ENU puts it at 90\), a dip of ([\d.]+) / ([\d.]+) deg\s+"
     r"and ([\d.]+) / ([\d.]+) uT", "real_validity.md", BROAD_PHYSICS, (0, 7, 1, 8, 2, 9)),
    ("acceptance: peak correlation", "docs/results.md", r"at the clock's peak \| ([\d.]+)-([\d.]+) \| ([\d.]+)-([\d.]+) \|", "acceptance_margins.md",
     ACCEPTANCE.format("peak_correlation"), (0, 1, 3, 4)),
    ("acceptance: clock", "docs/results.md", r"sample interval \(1-sigma\) \| ([\d.]+)-([\d.]+) ms \| ([\d.]+)-([\d.]+) ms \((\d+) of (\d+) fail\)",
     "acceptance_margins.md", ACCEPTANCE.format("clock"), (0, 1, 3, 4, 5, 6)),
    ("acceptance: residual", "docs/results.md", r"fast, GA\+DTW\) \| ([\d.]+)-([\d.]+) deg \| ([\d.]+)-([\d.]+) deg \((\d+) of (\d+) fail\)",
     "acceptance_margins.md", ACCEPTANCE.format("residual"), (0, 1, 3, 4, 5, 6)),
    ("acceptance: inliers", "docs/results.md", r"of the fit \(fast\) \| ([\d.]+)-([\d.]+) \| ([\d.]+)-([\d.]+) \((\d+) of (\d+) fail\)",
     "acceptance_margins.md", ACCEPTANCE.format("inliers"), (0, 1, 3, 4, 5, 6)),
    ("acceptance: gyro residual", "docs/results.md", r"\(physics, rig\) \| ([\d.]+)-([\d.]+) rad/s \| ([\d.]+)-([\d.]+) rad/s \|",
     "acceptance_margins.md", ACCEPTANCE.format("gyro_residual"), (0, 1, 3, 4)),
    ("acceptance: every foreign run", "docs/results.md", r"\(`peak_correlation` on all (\d+)\)", "acceptance_margins.md",
     r"\| `peak_correlation` \| [^|]*\|[^|]*\|[^|]*\|[^|]*\| (\d+) of \d+ \|"),
    ("the failure modes' gap fill", "docs/results.md", r"within ([\d.]+) s by `reference_rate`", "failure_modes.md",
     r"\| gapfill \| wb3 \| rig \|[^\n]*\| ([\d.]+) / [\d.]+ \|"),
    ("the shipped floor", "docs/estimators.md", r"shipped default (\d+), (\d+), (\d+) and (\d+) % above the best fixed R of each of trials A, B, C and D \(total\s+"
     r"RMSE ([\d.]+), ([\d.]+), ([\d.]+), ([\d.]+) deg against ([\d.]+), ([\d.]+), ([\d.]+), ([\d.]+)\)", "estimators_accuracy.md",
     r"\| A \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|\n\| B \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|\n\| C \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|\n\| D \| ([\d.]+) \| [^|]* \| [\d.]+ \| ([\d.]+) \([^)]*\) \| [\d.]+ \| [-+][\d.]+ \(\+?(-?\d+) %\) \| [-+][\d.]+ \(\+?(-?\d+) %\) \|", (2, 6, 10, 14, 0, 4, 8, 12, 1, 5, 9, 13)),
    ("the shipped floor on BROAD", "docs/estimators.md", r"on BROAD 02 and 07 at ([\d.]+)\s+and ([\d.]+) deg against ([\d.]+) and ([\d.]+) for the best fixed R",
     "estimators_accuracy.md", r"## BROAD trials[^\n]*\n[\s\S]*?\| wb3 R-adaptive \(default\) \| ([\d.]+) / [\d.]+ / [\d.]+ \| ([\d.]+) /[\s\S]*?per trial 02_undisturbed_slow_rotation_B: "
     r"([\d.]+) \([^)]*\), 07_undisturbed_fast_rotation_B: ([\d.]+)"),
    ("the best common floor", "docs/estimators.md", r"within (\d+) % of the best common fixed R on A, C and D \((\d+) % below to (\d+) % above\) and\s+(\d+) % above it on B",
     "estimators_accuracy.md", r"\| A \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|\n\| B \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|\n\| C \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|\n\| D \|[^\n]*\| [-+][\d.]+ \([-+](\d+) %\) \|", (3, 3, 2, 1)),
    ("what a fit hides", "docs/sync.md", r"under-reports the total error by ([\d.]+) deg \(trial B\) to ([\d.]+) deg \(trial D\)\s+on average over 20 seeds, with VQF 9D by ([\d.]+)-([\d.]+) deg", "sync_physics.md", FAST_HIDES, (5, 13, 7, 15)),
    ("what physics and the rig recover", "docs/sync.md", r"the rig recovers the true error to ([\d.]+)-([\d.]+) deg on trials A, C\s+and D, physics to ([\d.]+)-([\d.]+) deg on trial B", "sync_physics.md", FAST_HIDES + r"[\s\S]*?\| A \| wb3 \| ([\d.]+) / [\s\S]*?\| A \| vqf9d \| ([\d.]+) / [\s\S]*?\| C \| wb3 \| ([\d.]+) / [\s\S]*?\| C \| vqf9d \| ([\d.]+) / [\s\S]*?\| D \| wb3 \| ([\d.]+) / [\s\S]*?\| D \| vqf9d \| ([\d.]+) / ", (16, 21, 4, 6)),
    ("held-out scoring", "docs/sync.md", r"on trial C the held-out half scores ([\d.]+) deg against its true ([\d.]+) deg, and the held-out score is\s+below the truth on (\d+) of (\d+) recordings", "held_out.md", HELD_OUT + r"[\s\S]*?Held-out below the truth on (\d+) of (\d+) recordings", (4, 5, 8, 9)),
    ("held-out scoring", "docs/sync.md", r"half of trials A, C and D scores ([\d.]+) / ([\d.]+) / ([\d.]+) deg against ([\d.]+) / ([\d.]+) / ([\d.]+) deg true \(means of\s+5 seeds\); on trial B, whose free rotation spreads the error, ([\d.]+) deg against ([\d.]+) deg true", "held_out.md", HELD_OUT, (0, 4, 6, 1, 5, 7, 2, 3)),
    ("physics against the truth", "docs/sync.md", r"offset at mid-recording ([\d.]+) ms on\s+every trial[\s\S]*?at most ([\d.]+) ms at device time 0; drift ([\d.]+)-([\d.]+)\s+ppm; `q_world` ([\d.]+) deg on trial B \(goal 1 deg\), ([\d.]+)-([\d.]+) deg on the single-axis trials[\s\S]*?`q_body` ([\d.]+) deg on trial B, ([\d.]+)-([\d.]+) deg on the\s+single-axis trials", "sync_physics.md", PHYSICS_TRUTH, (18, 37, 2, 38, 21, 3, 57, 22, 40, 58)),
    ("physics' run time", "docs/sync.md", r"Run time ([\d.]+)-([\d.]+) s per device\.", "sync_physics.md", PHYSICS_TRUTH, (44, 8)),
    ("the InertiaCube3 model's magnitudes", "docs/virtual_lab.md", r"model's total RMSE is ([\d.]+) / ([\d.]+) / ([\d.]+) / ([\d.]+) deg in trials A / B / C / D",
     "estimators_accuracy.md", r"\| InertiaCube3 model \(device\) \| ([\d.]+) \([^)]*\) \| ([\d.]+) \([^)]*\) \| ([\d.]+) \([^)]*\) \| ([\d.]+) "),
    ("what a fit hides", "docs/tutorial.md", r"smaller than the truth, by ([\d.]+)-([\d.]+) deg for the WB-3 EKF", "sync_physics.md", FAST_HIDES, (5, 13)),
    ("validity: fitted methods", "docs/sync.md", r"score the true error \(([\d.]+) deg fast,\s+([\d.]+) deg GA\+DTW\)[\s\S]*?under-reports it: by ([\d.]+) deg \(WB-3\s+EKF\), ([\d.]+) deg \(VQF 9D\) and ([\d.]+) deg \(InertiaCube3 model\)[\s\S]*?hides more again \(([\d.]+), ([\d.]+) and ([\d.]+) deg\)", "sync_validity.md", r"\| (?:WB-3 EKF) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:WB-3 EKF) \| warped \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| warped \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| warped \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:ideal device) \| fast \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:ideal device) \| ga-dtw \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|", (34, 39, 4, 14, 24, 9, 19, 29)),
    ("validity: physics and the rig", "docs/sync.md", r"is within ([\d.]+) deg on the\s+free-rotation trial B[\s\S]*?is within\s+([\d.]+) deg for the WB-3 EKF and VQF 9D, and ([\d.]+) deg for the InertiaCube3 model", "sync_validity.md", r"\| (?:VQF 9D) \| physics \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| rig \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| rig \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([\d.]+) \|", (1, 9, 14)),
    ("the raw-gyro route", "docs/sync.md", r"\(the WB-3 EKF: ([-\d.]+) / ([-\d.]+) / ([-\d.]+) / ([-\d.]+) deg in A-D\)", "sync_validity_fast_fast-gyro.md", r"\| (?:WB-3 EKF) \| fast-gyro \| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| ([-+][\d.]+) [^|]*\| [\d.]+ \|"),
    ("the WB-3 over CAN", "docs/hardware.md", r"\| real rate \| BLF \| ([\d,]+) / ([\d,]+) \| (\d+) \| yes \(IMU CSV and raw log; attitude within ([\d.]+) deg\) \| ([\d.]+) s \| (\d+) s \(about a tenth of a core\) \| (\d+) ms \|\n\| real rate \| ASC \| [\d,]+ / [\d,]+ \| \d+ \| yes \(IMU CSV and raw log\) \| ([\d.]+) s \| (\d+) s \| (\d+) ms \|\n\| as fast as possible \| BLF \| [\d,]+ / [\d,]+ \| \d+ \| yes \(IMU CSV and raw log\) \| (\d+) s \(emulator (\d+) s\) \| (\d+) s \|", "wb3_can.md", r"\| 10 min \| 1\.0 \| \.blf \| \d+ \| (\d+) \| (\d+) \| (\d+) \| \d+ \| True / True \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?\| 10 min \| 1\.0 \| \.asc \| \d+ \| (\d+) \| (\d+) \| (\d+) \| \d+ \| True / True \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?\| 10 min \| max \| \.blf \| \d+ \| (\d+) \| (\d+) \| (\d+) \| \d+ \| True / True \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|", (0, 1, 2, 3, 6, 7, 5, 14, 15, 13, 22, 20, 23)),
    ("the rig against the truth", "docs/results.md", r"rig on A / C / D ([\d.]+) / ([\d.]+) / ([\d.]+) deg \(fast ([\d.]+) / ([\d.]+) / ([\d.]+)\); InertiaCube3 with the rig ([\d.]+) / ([\d.]+) / ([\d.]+) \(fast ([\d.]+) / ([\d.]+) / ([\d.]+)\)", "sync_physics.md", r"## Rig calibration[\s\S]*?\| A \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| A \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| C \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| C \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| D \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [\s\S]*?\| D \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / ", (0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11)),
    ("validity, the others", "docs/results.md", r"VQF 9D: ([\d.]+) / ([\d.]+) / ([\d.]+) / ([\d.]+) / ([\d.]+); InertiaCube3 model: fast ([\d.]+), rig ([\d.]+); ideal device: fast ([\d.]+)", "sync_validity.md", r"\| (?:VQF 9D) \| fast \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| physics \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| rig \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| ga-dtw \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:VQF 9D) \| warped \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| fast \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:InertiaCube3 model) \| rig \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|[\s\S]*?\| (?:ideal device) \| fast \| [^|]*\| [^|]*\| [^|]*\| [^|]*\| ([\d.]+) \|"),
    ("the best common floor", "docs/results.md", r"against the best common fixed R: ([-+]\d+) / ([-+]\d+) / ([-+]\d+) / ([-+]\d+) % total RMSE", "estimators_accuracy.md", r"\| A \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|\n\| B \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|\n\| C \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|\n\| D \|[^\n]*\| [-+][\d.]+ \(([-+]\d+) %\) \|"),
    ("interval coverage, the feature table", "docs/results.md", r"the rig's intervals hold (\d+) % of the truth, against 95 %; fitted scores are printed as lower bounds without intervals \(held on (\d+) % of totals, (\d+) % of axes\)", "interval_coverage.md", r"\| rig \(absolute\) \| \d+% of \d+ \| (\d+)% of \d+ \|[\s\S]*?\| fast \(fitted\) \| (\d+)% of \d+ \| (\d+)% of \d+ \|"),
    ("physics on the single-axis trials", "docs/sync.md", r"Physics on the single-axis trials \(([\d.]+)-([\d.]+) deg\)[\s\S]*?on (\d+)-(\d+) of 20 seeds: a single axis", "sync_physics.md", SINGLE_AXIS, (0, 15, 14, 2)),
    ("physics on the single-axis trials", "docs/results.md", r"physics on the single-axis trials fails \(`north_not_identified`\) on (\d+)-(\d+) of 20 seeds", "sync_physics.md", SINGLE_AXIS, (14, 2)),
    ("one DTW evaluation", "docs/sync.md", r"full DTW with dtaidistance ([\d.]+) s \(([\d.]+) hours\s+for the GA's 50,500 evaluations on one core\), banded with dtaidistance "
     r"([\d.]+) s \((\d+) s\), imubench's\s+batched kernel ([\d.]+) s \((\d+) s, both cores\)", "ga_dtw_choices.md",
     r"\| dtaidistance, full DTW \(one core\) \| ([\d.]+) \| ([\d.]+) h \|\n\| dtaidistance, band \+-50 \(one core\) \| ([\d.]+) \| (\d+) s \|\n"
     r"\| imubench kernel, band \+-50 \(both cores, batched\) \| ([\d.]+) \| (\d+) s \|"),
    ("reading the hour's CAN log", "docs/formats.md", r"\(2.9 million frames\) reads in ([\d.]+) s", "hour.md",
     r"\| read wb3 \| ([\d.]+) \|"),
    ("silent runs", "docs/results.md", r"(\d+) of (\d+) runs silently over 1 deg",
     "failure_modes.md", r"Silently more than 1 deg off: (\d+) of (\d+) runs"),
    ("R floor cost", "docs/results.md", r"costs ([-+]\d+) / ([-+]\d+) / ([-+]\d+) / ([-+]\d+) % against the best fixed R",
     "estimators_accuracy.md", r"\| A \|[^\n]*\(([-+]\d+) %\) \| [^\n]*\n\| B \|[^\n]*\(([-+]\d+) %\) \| [^\n]*\n"
                               r"\| C \|[^\n]*\(([-+]\d+) %\) \| [^\n]*\n\| D \|[^\n]*\(([-+]\d+) %\) \| "),
    ("validity, WB-3 EKF", "docs/results.md",
     r"WB-3 EKF: fast ([\d.]+), physics ([\d.]+), rig ([\d.]+), GA\+DTW ([\d.]+), paper-style \(along the warp\) ([\d.]+) deg",
     "sync_validity.md", r"\n".join(rf"\| WB-3 EKF \| {m} \|[^\n]*\| ([\d.]+) \|" for m in ("fast", "physics", "rig", "ga-dtw", "warped"))),
    ("the paper job's time", "docs/tutorial.md", r"speed table: ([\d.]+) s; ([\d.]+) s with `--method both`",
     "speed_table.md", PAPER_FAST + r"[^\n]*\n" + PAPER_BOTH),
    ("the paper job's time", "docs/tutorial.md", r"along the DTW warp \(([\d.]+) s in\s+bench/results/speed_table.md",
     "speed_table.md", PAPER_BOTH),
    ("the paper job's time", "docs/results.md", r"`--method both` ([\d.]+) s \(goal 90 s\)", "speed_table.md", PAPER_BOTH),
    ("the WB-3 EKF tuned", "docs/results.md", r"TAGP ([\d.]+) deg against the defaults' ([\d.]+)",
     "tune_wb3.md", r"mean ([\d.]+) deg; the defaults: ([\d.]+) deg"),
    ("a bag read in bulk", "docs/results.md", r"a BROAD-sized ROS 2 bag in ([\d.]+) s \(([\d.]+) s message by message",
     "rosbag_read.md", r"\| io.read of the bag \(bulk\) \| ([\d.]+) \|[^\n]*\n\| io.read of the bag, every message deserialised \(before\) \| ([\d.]+) \|"),
    ("the hour's stages", "docs/results.md", r"the 1-hour score: markers ([\d.]+) s, reading the CAN log ([\d.]+) s, align ([\d.]+) s,\s+"
     r"score ([\d.]+) s,\s+absolute ([\d.]+) s", "hour.md",
     r"\| markers \| ([\d.]+) \|\n\| read wb3 \| ([\d.]+) \|[\s\S]*?\| align \| ([\d.]+) \|\n\| score \| ([\d.]+) \|\n"
     r"\| absolute \| ([\d.]+) \|"),
    ("the EKF kernel", "docs/results.md", r"\| ([\d.]+) us/sample \(2,300x real time at 200 Hz; goal 1.0, over\), VQF ([\d.]+) us/sample", "speed_table.md", EKF_KERNEL),
    ("the EKF kernel", "docs/results.md", r"\| ([\d.]+) us/sample \(VQF ([\d.]+) in the same run\)", "speed_table.md", EKF_KERNEL),
    ("GA+DTW on trial A", "docs/results.md", r"plus 0.5 deg noise\) \| ([\d.]+) s \|", "speed_table.md", GA_DTW_A),
    ("the speed table's fast method", "docs/results.md", r"`runtime_s` \| ([\d.]+) s \(02\), ([\d.]+) s \(07\) \|", "speed_table.md",
     r"\| fast method, 02 [^|]*\| ([\d.]+) \|[\s\S]*?\| fast method, 07 [^|]*\| ([\d.]+) \|"),
    ("the speed table's whole process", "docs/results.md", r"--method fast` \| ([\d.]+) s \(02\), ([\d.]+) s \(07\); qmt's", "speed_table.md",
     r"\| whole process: score 02 --device wb3=ATT.csv --method fast \| ([\d.]+) \|[\s\S]*?"
     r"\| whole process: score 07 --device wb3=ATT.csv --method fast \| ([\d.]+) \|"),
    ("qmt on BROAD", "docs/results.md", r"take ([\d.]+) s and ([\d.]+) s on the same recordings", "qmt_compare.md",
     r"\| 02_undisturbed_slow_rotation_B \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|\n\| 07_undisturbed_fast_rotation_B \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|"),
    ("the failing fit", "docs/results.md", r"\| ([\d.]+) s, reported failed \(a good fit of all of 07's 3 minutes: ([\d.]+) s\)", "speed_table.md",
     r"\| fast method, 07 [^|]*\| ([\d.]+) \|[\s\S]*?\| fast method, a fit that cannot succeed [^|]*\| ([\d.]+) \|", (1, 0)),
    ("the hour", "docs/results.md", r"`simulate` \| ([\d.]+) s, (\d+) MB \((\d+) MB with its Vicon writer\)[\s\S]*?on the CAN log \| ([\d.]+) s, "
     r"(\d+) MB \((\d+) MB with its second writer\)[\s\S]*?--method fast` \| ([\d.]+) s, (\d+) MB; the fast method ([\d.]+) s \(WB-3\) "
     r"and ([\d.]+) s \(InertiaCube3\)", "hour.md",
     r"\| `imubench simulate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|[^\n]*\n\| `imubench estimate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|[^\n]*\n"
     r"\| `imubench score [^|]*\| ([\d.]+) \| (\d+) \| \d+ \|[\s\S]*?wb3: ([\d.]+) s[^)]*\); ic3: ([\d.]+) s"),
    ("the hour at 1 kHz", "docs/results.md", r"`score` \| ([\d.]+) s, (\d+) MB; ([\d.]+) s, (\d+) MB \((\d+) MB with its second writer\); ([\d.]+) s, "
     r"(\d+) MB; the fast method ([\d.]+) s on the WB-3", "hour_wb3_1000hz.md",
     r"\| `imubench simulate [^|]*\| ([\d.]+) \| (\d+) \| \d+ \|[^\n]*\n\| `imubench estimate [^|]*\| ([\d.]+) \| (\d+) \| (\d+) \|[^\n]*\n"
     r"\| `imubench score [^|]*\| ([\d.]+) \| (\d+) \| \d+ \|[\s\S]*?wb3: ([\d.]+) s"),
    ("GA+DTW on BROAD 02", "docs/results.md", r"whole evaluation \| ([\d.]+) s, with a progress bar", "speed_table.md",
     r"\| GA\+DTW on BROAD 02 [^|]*\| ([\d.]+) \|"),
    ("the paper job's time", "docs/results.md", r"\| `imubench paper --method both` \| ([\d.]+) s \|", "speed_table.md", PAPER_BOTH),
    ("imubench --help", "docs/results.md", r"\| `imubench --help` \| ([\d.]+) s \|", "speed_table.md", r"\| imubench --help \| ([\d.]+) \|"),
    ("the WB-3 EKF searched", "docs/results.md", r"24 points\) over A-D and all four BROAD trials by the rig: TAGP ([\d.]+) deg against the defaults' ([\d.]+)",
     "tune_search_wb3.md", r"mean ([\d.]+) deg; the defaults: ([\d.]+) deg"),
    ("the WB-3 EKF's NEES", "docs/results.md", r"is ([\d.]+) to ([\d.]+) on trials A-D and ([\d.]+) to ([\d.]+) on BROAD: overconfident",
     "nees_wb3.md", NEES_DEFAULTS),
    ("the WB-3 EKF's NEES", "docs/estimators.md", r"mean NEES ([\d.]+) to ([\d.]+)\son trials A-D against the truth and ([\d.]+) to ([\d.]+) on",
     "nees_wb3.md", NEES_DEFAULTS),
    ("the tuned WB-3 EKF's NEES", "docs/estimators.md", r"bring it to ([\d.]+) to ([\d.]+) on A-D, still overconfident, and not on BROAD \(([\d.]+) to ([\d.]+)\)",
     "nees_wb3.md", r"Mean NEES, tuned \(TAGP\): trials A-D ([\d.]+) to ([\d.]+), BROAD ([\d.]+) to ([\d.]+)\."),
    ("evo on TUM and bags", "docs/results.md", r"\(100 and 1000 poses\) to ([\d.]+)e-(\d+) deg", "evo_agreement.md",
     r"any statistic but sse: ([\d.]+)e-(\d+) deg"),
    ("markers to attitude", "docs/results.md", r"three-marker ([\d.]+) / ([\d.]+) deg, fit ([\d.]+) / ([\d.]+) deg \(fit (\d+) % lower\)",
     "markers_accuracy.md", MARKERS),
    ("markers to attitude", "docs/conventions.md", r"three-marker ([\d.]+) deg RMS \(([\d.]+) deg p95\), fit\s+([\d.]+) deg RMS \(([\d.]+) deg p95\): "
     r"the fit is (\d+) % better", "markers_accuracy.md", MARKERS),
    ("fast method accuracy", "docs/results.md", r"200 Hz: rotations ([\d.]+) / ([\d.]+) deg, offset ([\d.]+) ms, drift ([\d.]+) ppm, ([\d.]+) s max; "
     r"InertiaCube3 timing: ([\d.]+) / ([\d.]+) deg, ([\d.]+) ms, ([\d.]+) ppm, ([\d.]+) s", "sync_accuracy.md",
     SYNC_ACCURACY, (5, 6, 7, 8, 9, 0, 1, 2, 3, 4)),
    ("fast method accuracy", "docs/sync.md", r"1 ms stamp jitter \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \(identified 20/20\) \| ([\d.]+) \(median ([\d.]+)\) \|\n"
     r"\| WB-3-like: 200 Hz, 0.2 ms jitter \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \(identified 20/20\) \| ([\d.]+) \(median ([\d.]+)\) \|",
     "sync_accuracy.md", r"\| ic3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| \d+/\d+ \| ([\d.]+) \| ([\d.]+) \|\n"
     r"\| wb3 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| \d+/\d+ \| ([\d.]+) \| ([\d.]+) \|"),
    ("GA+DTW's fitness rate", "docs/sync.md", r"\(median ([\d.]+) / ([\d.]+) deg against ([\d.]+) / ([\d.]+) deg at\s+200 Hz\) and the offset the "
     r"same \(median ([\d.]+) against ([\d.]+) ms\)[\s\S]*?run time fell from (\d+) s to (\d+) s", "ga_dtw_rate.md",
     r"200 Hz: median q_world ([\d.]+) deg, q_body ([\d.]+) deg, offset ([\d.]+) ms, runtime ([\d.]+) s\n\n"
     r"<= 100 Hz: median q_world ([\d.]+) deg, q_body ([\d.]+) deg, offset ([\d.]+) ms, runtime ([\d.]+) s", (4, 5, 0, 1, 6, 2, 3, 7)),
    ("GA+DTW on trial A", "docs/sync.md", r"on trial A \(10,001 samples\) ([\d.]+) s with the default band", "speed_table.md", GA_DTW_A),
    ("GA+DTW on BROAD 02", "docs/sync.md", r"and ([\d.]+) s on BROAD 02 \(3 minutes", "speed_table.md",
     r"\| GA\+DTW on BROAD 02 \(286 Hz, 3 min; fitness at 95 Hz\), whole evaluation \| ([\d.]+) \|"),
    ("the fast method on the hour", "docs/sync.md", r"([\d.]+)-([\d.]+) s on an hour at 200 Hz", "hour.md",
     r"wb3: ([\d.]+) s \(within the goal; alignment ok\); ic3: ([\d.]+) s", (1, 0)),
    ("GA+DTW's band", "docs/sync.md", r"\| \+-0.25 s \(default\) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|\n\| \+-0.5 s \| ([\d.]+) \| "
     r"([\d.]+) \| ([\d.]+) \| ([\d.]+) \|\n\| \+-1.0 s \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|", "ga_dtw_choices.md",
     r"\| 0.25 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|\n\| 0.5 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|\n"
     r"\| 1.0 \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|"),
    ("the robustness audit", "docs/results.md", r"robustness audit: (\d+) damaged or hostile inputs[^|]*\| (\d+) refused naming the file, (\d+) flagged, "
     r"(\d+) accepted[^|]*\| `python bench/robustness_audit.py` \((\d+) s", "robustness_audit.md",
     r"# Robustness audit: (\d+) damaged or hostile inputs\n\n`python bench/robustness_audit.py`: (\d+) accepted, (\d+) flagged, (\d+) refused "
     r"\((\d+) s\)", (0, 3, 2, 1, 4)),
    ("physics on trial B", "docs/results.md", r"WB-3 EKF: physics on trial B ([\d.]+) deg \(fast ([\d.]+)\)",
     "sync_physics.md", r"\| B \| wb3 \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / "),
    ("physics and the rig against their goals", "docs/sync.md",
     r"physics on trial B with the WB-3 EKF, ([\d.]+) deg, meets 0.1; the rig on A, C,\s+D with the WB-3 EKF, ([\d.]+)-([\d.]+) deg, meets 0.1, "
     r"and its per-axis RMS lie within 0.3 deg of the\s+true ones on (\d+) % of \(seed, axis\), ([\d.]+) deg at worst",
     "sync_physics.md", r"\| B \| wb3 \| ([\d.]+) / [\s\S]*?## Rig calibration[\s\S]*?\| A \| wb3 \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / "
     r"undefined \|[\s\S]*?\| D \| wb3 \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / undefined \|", (0, 1, 4, 2, 6)),
    ("the InertiaCube3 with the rig", "docs/sync.md",
     r"within ([\d.]+) deg of the truth on trial C and misses the 0.2 goal on A \(([\d.]+)\) and D \(([\d.]+)\), against\s+the fast method's "
     r"([\d.]+)-([\d.]+) under-report; its per-axis RMS lie within 0.3 deg on (\d+)-(\d+) % of \(seed,\s+axis\), ([\d.]+) deg at worst",
     "sync_physics.md", r"\| A \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / [\s\S]*?"
     r"\| C \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / [\s\S]*?"
     r"\| D \| InertiaCube3 model \| ([\d.]+) / [-+][\d.]+ \| ([\d.]+) / [^\n]*\| (\d+) % / undefined \| ([\d.]+) / ", (4, 0, 8, 5, 9, 10, 6, 11)),
    ("physics' north on the single-axis trials", "docs/sync.md", r"a single axis leaves the field along it to the prior, and q_world is\s+([\d.]+)-([\d.]+) deg off at p95",
     "sync_physics.md", r"\| A \| wb3 \|(?: [^|]*\|){5} ([\d.]+) / [\s\S]*?\| D \| wb3 \|(?: [^|]*\|){5} ([\d.]+) / "),
    ("physics' coverage", "docs/sync.md", r"cover the error on (\d+)-(\d+) % of seeds \(offset\),\s+(\d+)-(\d+) % \(q_world\) and (\d+) % \(q_body on trial B; "
     r"(\d+)-(\d+) % on the single-axis trials\)", "sync_physics.md",
     r"\| A \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|[\s\S]*?\| B \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|[\s\S]*?"
     r"\| C \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|[\s\S]*?\| D \| wb3 \|[^\n]*\| (\d+) % / (\d+) % / (\d+) % \|", (6, 9, 4, 7, 5, 8, 2)),
    ("the failure modes' coverage", "docs/sync.md", r"the median error is ([\d.]+) times the offset's stated 1-sigma\), where[\s\S]*?its median\s+"
     r"error is ([\d.]+) times q_body's 1-sigma, within 2 on (\d+) % of the passing physics runs and (\d+) % of the rig's\. North's, which\s+"
     r"carries what the vertical leaves, is generous \(([\d.]+) times its 1-sigma\)",
     "failure_modes.md", r"- physics offset: [^\n]*median error / 1-sigma ([\d.]+)\n- physics body: [^\n]*within 2 \d+ \((\d+)%\); [^\n]*median error / 1-sigma ([\d.]+)\n"
     r"- physics north: [^\n]*median error / 1-sigma ([\d.]+)\n[\s\S]*?- rig body: [^\n]*within 2 \d+ \((\d+)%\)", (0, 2, 1, 4, 3)),
    ("BROAD's clock", "docs/sync.md", r"put the clock ([\d.]+)-([\d.]+) ms from the files' synchronisation", "audit_broad.md",
     r"\| 10_\w+ \| -([\d.]+) \+- [\d.]+ ms[\s\S]*?\| 30_\w+ \| -([\d.]+) \+- ", (1, 0)),
    ("the fast method against its goals", "docs/sync.md", r"the InertiaCube3-like stream misses the offset \(([\d.]+) ms\); both miss the drift\s+\((\d+) ppm and (\d+) ppm\)",
     "sync_accuracy.md", r"\| ic3 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \| ([\d.]+) \|[\s\S]*?\| wb3 \| [\d.]+ \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|", (0, 2, 1)),
    ("the fast method's speed", "docs/sync.md", r"the fast method at most ([\d.]+) s per device on trial B with the InertiaCube3's\s+timing and ([\d.]+) s at 200 Hz",
     "sync_accuracy.md", r"\| ic3 \|(?: [^|]*\|){5} ([\d.]+) \|[\s\S]*?\| wb3 \|(?: [^|]*\|){5} ([\d.]+) \|"),
    ("the fast method on BROAD", "docs/sync.md", r"([\d.]+)-([\d.]+) s on a\s+3-minute BROAD recording at 286 Hz",
     "speed_table.md", r"\| fast method, 02 [^|]*\| ([\d.]+) \|[\s\S]*?\| fast method, 07 [^|]*\| ([\d.]+) \|"),
    ("qmt on BROAD", "docs/sync.md", r"qmt's synchronisation and alignment take (\d+)-(\d+) s there", "qmt_compare.md",
     r"\| 02_\w+ \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|\n\| 07_\w+ \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|", (1, 0)),
    ("GA+DTW's rate, one seed", "docs/sync.md", r"one seed of three missed the\s+offset by ([\d.]+) ms where the full rate missed it by ([\d.]+) ms",
     "ga_dtw_rate.md", r"\| 200 Hz \(paper\) \| 0 \|(?: [^|]*\|){2} ([\d.]+) \|[\s\S]*?\| <= 100 Hz \(default\) \| 0 \|(?: [^|]*\|){2} ([\d.]+) \|", (1, 0)),
    ("single-axis detection", "docs/sync.md", r"A, C, D flagged on (\d+) of 20 seeds each \(spread ([\d.]+)-([\d.]+)\), B on none \(([\d.]+)-([\d.]+)\)",
     "sync_physics.md", r"\| A \| (\d+) of 20 \| [\d.]+ / [\d.]+ \|\n\| B \| 0 of 20 \| ([\d.]+) / ([\d.]+) \|\n\| C \| 20 of 20 \| ([\d.]+) / "
     r"[\d.]+ \|\n\| D \| 20 of 20 \| [\d.]+ / ([\d.]+) \|", (0, 3, 4, 1, 2)),
    ("q_body against attitude-fitting alignments", "docs/results.md", r"\(`python bench/body_definition.py --seeds 10`: (\d+) % of (\d+) virtual-lab runs",
     "body_definition.md", BODY_DEFINITION, (8, 4)),
    ("against 6e1bdee", "docs/results.md", r"\(base / this: `simulate` ([\d.]+)x,\s+`estimate` ([\d.]+)x, `score --method fast` ([\d.]+)x\), far short of issue 26's 2.5x, "
     r"and slower on the\s+attitudes of a 3-minute BROAD recording \(([\d.]+)x:[\s\S]*?on GA\+DTW with the WB-3 EKF on trial A\s+\(([\d.]+)x[,)]",
     "versus_6e1bdee_600s.md", r"\| simulate \(600 s trial\) \| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| estimate [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n"
     r"\| score DIR [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| score BROAD 02 [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| score trial A [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|"),
    ("against 6e1bdee on an hour", "docs/results.md", r"best of 2\): `simulate`\s+([\d.]+)x, `estimate` ([\d.]+)x, `score --method fast` ([\d.]+)x, against the issue's 2x",
     "versus_6e1bdee_3600s.md", r"\| simulate \(3600 s trial\) \| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n\| estimate [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|\n"
     r"\| score DIR [^|]*\| [\d.]+ \| [\d.]+ \| ([\d.]+)x \|"),
    ("the same outputs as d37f447", "docs/results.md", r"all (\d+) documented commands, with the (\d+) files they\s+write, give what they gave at d37f447",
     "same_outputs_d37f447.md", r"- Commands: (\d+) run, \1 with the same exit status and output.\n- Files: (\d+) written [^;]*; \d+ byte for byte the same, "
     r"\d+ the same but for run times, the run's folder, row order or a PDF's creation date, 0 PNG figures with some pixels different, 0 different, "
     r"0 in one run only"),
    ("the suite's run time", "docs/results.md", r"the tests took (\d+) min ([\d.]+) s on 2 cores from a fresh clone, against (\d+) min ([\d.]+) s\s+"
     r"one after the other \(`python -m pytest`, quicker for a single test or file\) and 6e1bdee's (\d+) min ([\d.]+) s for its (\d+)\s+"
     r"tests, after an install of (\d+) min ([\d.]+) s", "suite_time.md",
     r"\| 6e1bdee \(the base\) \| [^|]* \| [^|]* \| (\d+) min ([\d.]+) s \| (\d+) passed[^|]*\|\n"
     r"\| \w+ \(this\) \| `[^`]*-n auto[^`]*` \| (\d+) min ([\d.]+) s \| (\d+) min ([\d.]+) s \| \d+ passed[^|]*\|\n"
     r"\| \w+ \(this\) \| `\.venv/bin/python -m pytest` \| \(installed\) \| (\d+) min ([\d.]+) s \|", (5, 6, 7, 8, 0, 1, 2, 3, 4)),
    ("the suite's run time", "docs/results.md", r"The test suite runs on every core: (\d+) min ([\d.]+) s from a fresh\s+clone against 6e1bdee's (\d+) min ([\d.]+) s",
     "suite_time.md", r"\| 6e1bdee \(the base\) \| [^|]* \| [^|]* \| (\d+) min ([\d.]+) s \|[^\n]*\n\| \w+ \(this\) \| `[^`]*-n auto[^`]*` \| [^|]* \| "
     r"(\d+) min ([\d.]+) s \|", (2, 3, 0, 1)),
    ("the first run after installing", "docs/results.md", r"The first WB-3 estimate after installing takes ([\d.]+)x the second \(goal 1.3x\)", "versus_6e1bdee_600s.md",
     r"The first WB-3 estimate after installing takes ([\d.]+)x the second with this checkout"),
    ("the install step", "docs/results.md", r"so the install step takes ([\d.]+) s against 6e1bdee's ([\d.]+) s", "versus_6e1bdee_600s.md",
     r"\| `pip install --no-deps -e` [^|]*\| ([\d.]+) \| ([\d.]+) \|", (1, 0)),
    ("GA+DTW on the trial's own devices", "docs/results.md", r"\| the same trial as simulated \(seed 0\): the WB-3 EKF's attitudes, the InertiaCube3's \| ([\d.]+) s, ([\d.]+) s \|",
     "speed_table.md", GA_OWN),
    ("GA+DTW on the trial's own devices", "docs/results.md", r"on the trial's own devices, in the same run, ([\d.]+) s \(WB-3 EKF\) and ([\d.]+) s \(InertiaCube3\)",
     "speed_table.md", GA_OWN),
    ("GA+DTW on the trial's own devices", "docs/sync.md", r"on the trial's own devices, in the same run,\s+([\d.]+) s with the WB-3 EKF and ([\d.]+) s with the InertiaCube3",
     "speed_table.md", GA_OWN),
    ("GA+DTW's clock", "docs/sync.md", r"offset errors of ([\d.]+) ms on an ideal device\)", "ga_dtw_choices.md", r"\| 0.25 \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|"),
]


def _figures(path, pattern):
    text = (REPO / path).read_text()
    found = re.search(pattern, text)
    assert found, f"{path}: no match for {pattern!r}"
    return list(found.groups())


@pytest.mark.parametrize(("what", "doc", "words", "result", "result_words", "order"),
                         [c if len(c) == 6 else (*c, None) for c in CLAIMS], ids=[f"{c[0]} ({c[1]})" for c in CLAIMS])
def test_a_documented_figure_is_its_result_files(what, doc, words, result, result_words, order):
    """``order``, where given, says which of the result file's figures each quoted one is (a document may list them
    in another order)."""
    quoted = [q.replace(",", "") for q in _figures(doc, words)]  # 4,000 as 4000
    measured = [m.replace(",", "") for m in _figures(RESULTS / result, result_words)]
    if order is not None:
        measured = [measured[k] for k in order]
    assert _quotes(quoted, measured), f"{what}: {doc} says {quoted}, {result} has {measured}"


def _quotes(quoted, measured):
    """Whether the document's figures ``quoted`` are the result file's printed ``measured``, each rounded to the digits
    the document writes (0.0545 -> 0.055; a printed tie such as -1.125 may be written either way), one for one."""
    def rounded(m, digits, how):
        return float(Decimal(m).quantize(Decimal(1).scaleb(-digits), rounding=how))

    return len(quoted) == len(measured) and all(
        float(q) in {rounded(m, len(q.split(".")[1]) if "." in q else 0, how) for how in (ROUND_HALF_UP, ROUND_HALF_DOWN)}
        for q, m in zip(quoted, measured))


NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?")


def _table(path, after):
    """The rows (lists of cells) of the first markdown table after the words ``after`` in ``path``."""
    text = (REPO / path).read_text()
    assert after in text, f"{path}: no {after!r}"
    lines = text.split(after, 1)[1].splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("| "))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("| "):
            break
        rows.append([cell.strip().strip("*") for cell in line.strip().strip("|").split(" | ")])
    return rows


def _validity_rows():
    """docs/sync.md's validity table against sync_validity.md's totals (the roll / pitch / yaw in brackets left out)."""
    names = {"GA+DTW": "ga-dtw", "paper-style (along the warp)": "warped", "paper-style": "warped"}
    measured = {(r[0], r[1]): [n for c in r[2:] for n in NUMBER.findall(re.sub(r"\([^)]*\)", "", c))]
                for r in _table(RESULTS / "sync_validity.md", "Negative: the score")}
    for row in _table("docs/sync.md", "Validity, `python bench/sync_validity.py --seeds 5`"):
        yield f"{row[0]}, {row[1]}", [n for c in row[2:] for n in NUMBER.findall(c)], measured[(row[0], names.get(row[1], row[1]))]


def _physics_rows():
    """docs/sync.md's table of physics and the rig against the truth against sync_physics.md's two tables."""
    fits = {(r[0], r[1]): [NUMBER.findall(c) for c in r[2:4]] for r in _table(RESULTS / "sync_physics.md", "(nominal 68 % offset and world, 61 % body).")}
    rigs = {(r[0], r[1]): [NUMBER.findall(c) for c in r[2:4]] for r in _table(RESULTS / "sync_physics.md", "## Rig calibration")}
    for row in _table("docs/sync.md", "RMSE, mean of |.| over the seeds (the mean signed gap in brackets):"):
        trial = row[0]
        (phys, fast), (vphys, vfast) = fits[(trial, "wb3")], fits[(trial, "vqf9d")]
        if trial == "B":  # the calibration trial: no rig
            expected = [*phys, *fast, vphys[0], vfast[0]]
        else:
            rig, vrig, (ic3, ic3_fast) = rigs[(trial, "wb3")][0], rigs[(trial, "vqf9d")][0], rigs[(trial, "InertiaCube3 model")]
            expected = [*phys, *rig, *fast, vphys[0], vrig[0], vfast[0], *ic3, *ic3_fast]
        yield f"trial {trial}", [n for c in row[1:] for n in NUMBER.findall(c)], expected


@pytest.mark.parametrize("table", [_validity_rows, _physics_rows], ids=["sync validity", "physics and the rig"])
def test_a_documented_table_is_its_result_files(table):
    rows = list(table())
    assert len(rows) >= 4
    for what, quoted, measured in rows:
        assert _quotes(quoted, measured), f"{what}: the document says {quoted}, the result file {measured}"


PROVENANCE = re.compile(r"^(?:- row \d+: )?(?:Written by `(?:python|\S+/python) (bench/\w+\.py)[^`]*` on \d{4}-\d\d-\d\d \d\d:\d\d UTC at commit "
                        r"([0-9a-f]{7,40})|Provenance recovered from git \(this file predates recorded provenance\): `(?:python|\S+/python) "
                        r"(bench/\w+\.py)[^`]*`, committed in ([0-9a-f]{7,40}) on \d{4}-\d\d-\d\d)", re.M)


@pytest.mark.parametrize("result", sorted(p.name for p in RESULTS.glob("*.md")))
def test_every_result_file_says_which_run_wrote_it(result):
    """A result file ends with the command that wrote it, its commit and machine (bench/provenance.py), or, for a
    file older than that line, the same recovered from git, saying so; the command's script exists, and the commit
    is in this repository's history (where it has the whole history)."""
    import subprocess

    text = (RESULTS / result).read_text()
    found = [(m.group(1) or m.group(3), m.group(2) or m.group(4)) for m in PROVENANCE.finditer(text)]
    assert found, f"bench/results/{result}: no provenance line (bench/provenance.write_result writes one)"
    history = (REPO / ".git").exists() and subprocess.run(
        ["git", "rev-parse", "--is-shallow-repository"], cwd=REPO, capture_output=True, text=True).stdout.strip() == "false"
    for script, commit in found:
        assert (REPO / script).is_file(), f"bench/results/{result}: its command runs {script}, which does not exist"
        if history:  # a shallow clone lacks the older commits
            known = subprocess.run(["git", "cat-file", "-e", f"{commit}^{{commit}}"], cwd=REPO, capture_output=True).returncode == 0
            assert known, f"bench/results/{result}: commit {commit} is not in this repository's history"


def test_the_measured_coverage_of_every_95_percent_interval_is_near_95():
    """The intervals that imubench prints as 95 % intervals hold the truth at 90-99 % in their benchmarks' last runs:
    the paper tables' rig cells over 20 seeds (bench/interval_coverage.py) and every known-answer process
    (bench/known_answers.py). A rerun that measures worse fails here until the interval, or the claim, is mended."""
    text = (RESULTS / "interval_coverage.md").read_text()
    rig = re.search(r"\| rig \(absolute\) \| \d+% of (\d+) \| (\d+)% of \d+ \|", text)
    assert rig and int(rig.group(1)) >= 20 * 16 and 90 <= int(rig.group(2)) <= 99, rig and rig.groups()
    known = re.findall(r"\| \d+ of (\d+) \| ([\d.]+) % \+- [\d.]+ \|", (RESULTS / "known_answers.md").read_text())
    assert len(known) == 6 and all(int(n) >= 1000 and 90.0 <= float(c) <= 99.0 for n, c in known), known
