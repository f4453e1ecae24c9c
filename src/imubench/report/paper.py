"""``imubench paper``: trials A-D in the virtual lab, the WB-3 EKF and the InertiaCube3 model,
synchronised and aligned by the fast method and/or GA+DTW, scored as the paper's Tables III-VI.

For every trial, seed and method, the simulation goes through the evaluation path
(:func:`imubench.evaluate.evaluate`: estimate, align, score), as ``imubench score`` would take
it; the report adds what is its own: the RMS roll, pitch and yaw errors pooled over the seeds
with 95 % moving-block bootstrap intervals (1 s blocks; errors are correlated in time) beside
the errors with the true clock and alignment of the simulation, figures and report.md. Outputs in ``out``: ``tables.md``,
``tables.csv``, ``results.json``, figures (PNG and PDF) and ``report.md``.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from imubench import __version__
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries
from imubench.evaluate import Session, evaluate
from imubench.metrics import bootstrap_rms_ci, euler_errors_deg, rms
from imubench.score import DeviceScore, ScoredSamples, ScoreResult
from imubench.sim import load_trial, simulate

TRIALS = ("A", "B", "C", "D")
TABLES = {"A": "III", "B": "IV", "C": "V", "D": "VI"}
DEVICES = ("WB-3", "InertiaCube3")
NAMES = {"WB-3": "wb3", "InertiaCube3": "ic3"}  # device label -> its name in the recording (and the truth)
ESTIMATOR = "wb3"  # the WB-3's raw data go through the paper's R-adaptive EKF
METHODS = ("fast", "ga-dtw")
PAPER = {  # the paper's Tables III-VI (real hardware), RMS roll / pitch / yaw in degrees
    ("A", "WB-3"): (1.23, 0.9, 2.80), ("A", "InertiaCube3"): (2.25, 1.07, 2.52),
    ("B", "WB-3"): (1.06, 2.54, 3.32), ("B", "InertiaCube3"): (2.07, 5.92, 2.90),
    ("C", "WB-3"): (2.22, 0.63, 1.80), ("C", "InertiaCube3"): (6.57, 2.94, 4.52),
    ("D", "WB-3"): (1.88, 2.69, 1.32), ("D", "InertiaCube3"): (1.06, 1.53, 1.40),
}


@dataclass
class Run:
    """One trial and seed: the evaluation path's result for each method, and the devices' sample intervals."""

    trial: str
    seed: int
    results: dict[str, ScoreResult] = field(default_factory=dict)  # method -> result (devices "wb3", "ic3")
    ic3_intervals_s: np.ndarray | None = None
    wb3_intervals_s: np.ndarray | None = None

    @property
    def reference(self) -> AttitudeSeries:
        return next(iter(self.results.values())).reference

    def device(self, label: str, method: str) -> DeviceScore:
        """The score of device ``label`` ("WB-3", "InertiaCube3") with ``method``."""
        return self.results[method].devices[NAMES[label]]


def euler_errors(samples: ScoredSamples) -> np.ndarray:
    """Per-sample roll / pitch / yaw errors (T, 3), degrees, of scored samples."""
    return euler_errors_deg(samples.q_ref_wxyz, samples.q_dev_wxyz)


def run_paper(methods: tuple[str, ...], seeds: int, progress: Callable[[str], None] | None = None) -> list[Run]:
    """Simulate every trial and seed, and evaluate it with each method."""
    runs = []
    for trial in TRIALS:
        for seed in range(seeds):
            sim = simulate(load_trial(trial), seed)
            session = Session.from_simulation(sim, tuple(NAMES.values()))
            run = Run(trial, seed, ic3_intervals_s=np.diff(sim.ic3.t_s), wb3_intervals_s=np.diff(sim.wb3.t_s))
            for method in methods:
                if progress:
                    progress(f"trial {trial}, seed {seed}, {method}")
                run.results[method] = evaluate(session, method=method, estimator=ESTIMATOR)
            runs.append(run)
    return runs


def _summary(runs: list[Run], trial: str, device: str, method: str) -> dict[str, Any]:
    """RMS roll/pitch/yaw over the seeds' samples, their 95 % block-bootstrap CI, and the true ones."""
    scores = [r.device(device, method) for r in runs if r.trial == trial]
    err = np.vstack([euler_errors(d.samples) for d in scores])
    true = np.vstack([euler_errors(d.true_samples) for d in scores])
    rate = 1.0 / float(np.median(np.diff(next(r for r in runs if r.trial == trial).reference.t_s)))
    lo, hi = bootstrap_rms_ci(err, block=int(round(rate)), n_boot=1000, seed=0)
    return {
        "rms_deg": [rms(err[:, k]) for k in range(3)],
        "ci95_deg": [[float(lo[k]), float(hi[k])] for k in range(3)],
        "true_rms_deg": [rms(true[:, k]) for k in range(3)],
        "n_samples": int(len(err)),
    }


def write_outputs(runs: list[Run], methods: tuple[str, ...], out: Path, settings: dict[str, Any], *, overwrite: bool) -> dict[str, Any]:
    """Tables (Markdown, CSV, JSON), figures and report.md in ``out``."""
    from imubench.io.results import write_csv, write_json, write_text
    from imubench.report import figures

    out.mkdir(parents=True, exist_ok=True)
    summary = {m: {t: {d: _summary(runs, t, d, m) for d in DEVICES} for t in TRIALS} for m in methods}
    alignments = [
        {"trial": r.trial, "seed": r.seed, "device": d, "method": m,
         "alignment": r.device(d, m).alignment.as_dict(),
         "truth": r.device(d, m).true_alignment.as_dict()}
        for r in runs for d in DEVICES for m in methods
    ]
    doc = {"schema": "imubench-paper", "schema_version": 1, "settings": settings, "tables": summary, "alignments": alignments,
           "paper_tables_deg": {f"{t}/{d}": v for (t, d), v in PAPER.items()}}
    write_json(doc, out / "results.json", overwrite=overwrite)
    rows = [
        [m, t, TABLES[t], d, axis, f"{s['rms_deg'][k]:.4f}", f"{s['ci95_deg'][k][0]:.4f}",
         f"{s['ci95_deg'][k][1]:.4f}", f"{s['true_rms_deg'][k]:.4f}", PAPER[(t, d)][k], s["n_samples"]]
        for m in methods for t in TRIALS for d in DEVICES for s in (summary[m][t][d],) for k, axis in enumerate(("roll", "pitch", "yaw"))
    ]
    header = ["method", "trial", "table", "device", "axis", "rms_deg", "ci95_low_deg", "ci95_high_deg", "true_rms_deg", "paper_rms_deg", "n_samples"]
    write_csv(rows, out / "tables.csv", header=header, overwrite=overwrite)
    md = _tables_markdown(summary, methods, settings)
    write_text(md, out / "tables.md", overwrite=overwrite)
    figs = figures.draw_all(runs, methods, out, overwrite=overwrite)
    write_text(_report(md, figs, runs, methods, settings), out / "report.md", overwrite=overwrite)
    return doc


def _tables_markdown(summary: dict, methods: tuple[str, ...], settings: dict[str, Any]) -> str:
    lines = [f"# Tables III-VI, reproduced in the virtual lab ({settings['seeds']} seed(s) per trial)", "",
             "RMS roll / pitch / yaw error in degrees, scored against the Vicon attitude after synchronisation and alignment, "
             "with 95 % block-bootstrap intervals; **true**: the same device with the simulation's true clock and alignment; "
             "**paper**: the paper's measurement on real hardware.", ""]
    for t in TRIALS:
        lines += [f"## Table {TABLES[t]}: trial {t} ({load_trial(t).description})", "",
                  "| device | method | roll | pitch | yaw | true roll / pitch / yaw | paper roll / pitch / yaw |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for d in DEVICES:
            for m in methods:
                s = summary[m][t][d]
                cells = [f"{s['rms_deg'][k]:.2f} [{s['ci95_deg'][k][0]:.2f}, {s['ci95_deg'][k][1]:.2f}]" for k in range(3)]
                true = " / ".join(f"{v:.2f}" for v in s["true_rms_deg"])
                paper = " / ".join(f"{v:.2f}" for v in PAPER[(t, d)])
                lines.append(f"| {d} | {m} | " + " | ".join(cells) + f" | {true} | {paper} |")
        lines.append("")
    return "\n".join(lines)


def _report(tables_md: str, figs: dict[str, str], runs: list[Run], methods: tuple[str, ...], settings: dict[str, Any]) -> str:
    lines = ["# imubench paper report", "",
             f"imubench {__version__}, Python {platform.python_version()}, numpy {np.__version__}; "
             f"methods: {', '.join(methods)}; seeds per trial: {settings['seeds']}; experiment run time (before writing) {settings['runtime_s']:.1f} s.", "",
             "The paper's experiment (Sessa et al., trials A-D) in imubench's MuJoCo virtual lab: the WB-3's raw data "
             "through the WB-3 EKF (R-adaptive, section 2.2) and the InertiaCube3 model's own output, each on its own clock "
             "and in its own frames, synchronised and aligned to the Vicon attitude, then scored. Settings of the device "
             "models: sim_models/defaults.toml; methods: docs/sync.md.", ""]
    lines += ["## Alignments against the truth", "", "| trial | seed | device | method | world deg | body deg | offset ms | drift ppm | flags |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    from imubench.core import rotations as rot

    for r in runs:
        for d, m in ((d, m) for d in DEVICES for m in methods):
            al, tr = r.device(d, m).alignment, r.device(d, m).true_alignment
            flags = ", ".join(f.split(":")[0] for f in al.flags) or "-"
            lines.append(f"| {r.trial} | {r.seed} | {d} | {m} | {np.degrees(rot.angle_between(al.q_world, tr.q_world)):.2f} | "
                         f"{np.degrees(rot.angle_between(al.q_body, tr.q_body)):.2f} | {(al.offset_s - tr.offset_s) * 1e3:+.2f} | "
                         f"{al.drift_ppm - tr.drift_ppm:+.1f} | {flags} |")
    lines += ["", "Single-axis trials (A, C, D) leave one rotation split arbitrarily between q_world and q_body: their large "
              "world/body errors do not change the aligned attitude. Offsets include each device's own lag (the InertiaCube3's "
              "data are about 5 ms old at their stamps; the WB-3's sensors lag about 5 ms).", ""]
    lines += [tables_md.replace("# Tables", "## Tables", 1), "", "## Figures", ""]
    for title, name in figs.items():
        lines += [f"### {title}", "", f"![{title}]({name})", ""]
    return "\n".join(lines)


def paper(out: Path, method: str = "fast", seeds: int = 1, *, overwrite: bool = False, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the whole job and write its outputs; returns the results document."""
    if method not in (*METHODS, "both"):
        raise ImubenchError(f"unknown method {method!r}: expected fast, ga-dtw or both")
    if not (isinstance(seeds, int) and seeds >= 1):
        raise ImubenchError(f"--seeds must be a positive integer, got {seeds!r}")
    out = Path(out)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise ImubenchError("the folder exists and is not empty; refusing to overwrite it (pass --force)", source=out)
    methods = METHODS if method == "both" else (method,)
    start = time.perf_counter()
    runs = run_paper(methods, seeds, progress)
    settings = {"method": method, "seeds": seeds, "runtime_s": time.perf_counter() - start, "trials": list(TRIALS)}
    return write_outputs(runs, methods, out, settings, overwrite=overwrite)
