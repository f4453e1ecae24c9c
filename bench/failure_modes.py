"""The virtual lab's failure-mode trials, each over seeds: physics fails loudly or is right, the rig scores them.

Run: python bench/failure_modes.py [--seeds 5] [--out bench/results]

Per trial (lowrot: little rotation; magnet: a dipole fixed in the room; iron: a hard iron attached to the
WB-3 at 25 s; gapfill: two spline-filled Vicon gaps and a marker swap; jitter: host-stamped WB-3 with
0.3 ms jitter; B for comparison) and seed, the WB-3 scored by VQF 9D and the WB-3 EKF with physics and with
a rig calibrated on trial B of the same seed, against the truth's score: the status and reason, and the
difference from the true alignment's score. The goals (issue 22): with the rig within 0.15 deg of the truth,
physics within 1 deg or failed, never silently more than 1 deg off; gap-filled spans found within 0.1 s.
Also how often the stated 1-sigma of the offset, q_body and q_world covers the alignment's error
against the truth, among the runs that passed. Writes failure_modes.md and .json.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from provenance import WRITTEN_BY, write_result

from imubench.cli.main import main as cli
from imubench.pipeline.evaluation import AlignOptions, evaluate
from imubench.pipeline.loading import load_rig, load_session

REPO = Path(__file__).resolve().parents[1]
TRIALS = ("B", "lowrot", "translation", "magnet", "iron", "gapfill", "jitter", "tilted")
FILTERS = ("vqf9d", "wb3")


def run(seeds: int, work: Path) -> dict:
    rows = []
    for seed in range(seeds):
        folders = {}
        for trial in TRIALS:
            folders[trial] = work / f"{trial}-{seed}"
            assert cli(["-q", "simulate", trial, "--out", str(folders[trial]), "--seed", str(seed)]) == 0
        rig_file = work / f"rig-{seed}.json"
        assert cli(["-q", "calibrate", str(folders["B"]), "--only", "wb3", "--out", str(rig_file)]) == 0
        rig = load_rig(rig_file)
        for trial in TRIALS:
            session = load_session(folders[trial], raw=True, only=["wb3"])
            truth_doc = json.loads((folders[trial] / "truth.json").read_text())
            for name in FILTERS:
                for method in ("physics", "rig"):
                    result = evaluate(session, method=method, estimator=name, options=AlignOptions(rig=rig if method == "rig" else None))
                    dev = result.devices["wb3"]
                    row = {"trial": trial, "seed": seed, "filter": name, "method": method, "status": dev.status,
                           "failure": sorted({r.split(":")[0] for r in dev.alignment.failure} - {"fix"}),
                           "vs_truth_deg": dev.errors.total_rmse_deg - dev.true_errors.total_rmse_deg,
                           "health": sorted({f.check for f in result.health})}
                    if method == "physics":  # what physics checks before it trusts the field (the raw IMU's: either filter)
                        d = dev.alignment.diagnostics
                        spans = d.get("field_disturbed_spans_s") or []
                        row["checks"] = {"frames_deg": d.get("gyro_to_mag_frame_deg"), "allowed_deg": d.get("gyro_to_mag_frame_allowed_deg"),
                                         "heading_deg": d.get("field_heading_variation_deg"), "offset_step_uT": d.get("mag_offset_change_uT"),
                                         "room_fixed_deg": d.get("field_room_fixed_deg"), "room_fixed_z": d.get("field_room_fixed_z"),
                                         "north_deg": dev.alignment.uncertainty.get("world_deg"),
                                         "disturbed_from_s": spans[0][0] if spans else None}
                    if dev.truth_error is not None:  # the alignment's own error, beside its stated 1-sigma
                        u = dev.alignment.uncertainty
                        row["error"] = {"offset": (abs(dev.truth_error.offset_ms), u.get("offset_s", np.nan) * 1e3),
                                        "body": (dev.truth_error.body_deg, u.get("body_deg", np.nan)),
                                        "north": (abs(dev.truth_error.north_deg), u.get("world_deg", np.nan)),
                                        "tilt": (dev.truth_error.tilt_deg, u.get("tilt_deg", np.nan))}
                    if dev.score_sigma is not None:
                        row["score_sigma_deg"] = dev.score_sigma.total_deg
                    filled = truth_doc["reference"].get("filled_spans_s")
                    if filled:
                        for check in ("reference_rate", "gap_filled"):
                            found = [sp for f in result.health if f.check == check for sp in f.spans_s]
                            row[f"{check}_edge_error_s"] = [min((max(abs(a - x), abs(b - y)) for x, y in found), default=float("inf"))
                                                            for a, b in filled]
                    rows.append(row)
                    print(trial, seed, name, method, dev.status, row["failure"], f"{row['vs_truth_deg']:+.3f}", flush=True)
    return {"seeds": seeds, "rows": rows}


def markdown(doc: dict, seconds: float) -> str:
    lines = ["# The virtual lab's failure-mode trials", "",
             f"`python bench/failure_modes.py --seeds {doc['seeds']}`. The WB-3 of each trial and seed, scored with physics and with "
             "a rig calibrated on trial B of the same seed; `vs truth`: the total RMSE less the true alignment's (deg).", "",
             "| trial | filter | method | failed (reasons) | ok: vs truth, min / max | ok and more than 1 deg off | gap-fill edges, max s: reference_rate / gap_filled |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for trial in TRIALS:
        for name in FILTERS:
            for method in ("physics", "rig"):
                rs = [r for r in doc["rows"] if (r["trial"], r["filter"], r["method"]) == (trial, name, method)]
                ok = [r["vs_truth_deg"] for r in rs if r["status"] == "ok"]
                reasons = sorted({x for r in rs for x in r["failure"]})
                failed = sum(r["status"] != "ok" for r in rs)
                edges = [e for r in rs for e in r.get("reference_rate_edge_error_s", [])]
                marked = [e for r in rs for e in r.get("gap_filled_edge_error_s", [])]
                lines.append(f"| {trial} | {name} | {method} | {failed} of {len(rs)}{' (' + ', '.join(reasons) + ')' if reasons else ''} | "
                             + (f"{min(ok):+.3f} / {max(ok):+.3f}" if ok else "-") + f" | {sum(abs(v) > 1.0 for v in ok)} | "
                             + (f"{max(edges):.3f} / {max(marked):.3f}" if edges else "-") + " |")
    lines += ["", "Coverage of the stated 1-sigma among the runs that passed: the alignment's error against the truth within 1 and 2 "
              "1-sigmas (nominal 68 and 95 % for the offset, north and one tilt component; 61 and 97 % for q_body's 3-D angle against "
              "its RMS 1-sigma; north is q_world's heading about the true up, the tilt the angle between the up it puts in the "
              "reference world and the true one):", ""]
    for method in ("physics", "rig"):
        for param in ("offset", "body", "north", "tilt"):
            pairs = [r["error"][param] for r in doc["rows"] if r["method"] == method and r["status"] == "ok" and "error" in r
                     and np.isfinite(r["error"][param][1]) and np.isfinite(r["error"][param][0])]
            if pairs:
                unit = "ms" if param == "offset" else "deg"
                lines.append(f"- {method} {param}: within 1-sigma {sum(e <= s for e, s in pairs)} of {len(pairs)} "
                             f"({np.mean([e <= s for e, s in pairs]):.0%}), within 2 {sum(e <= 2 * s for e, s in pairs)} "
                             f"({np.mean([e <= 2 * s for e, s in pairs]):.0%}); median error {np.median([e for e, _ in pairs]):.4f} {unit}, "
                             f"median error / 1-sigma {np.median([e / s for e, s in pairs]):.2f}")
    lines += ["", "What physics checks before it trusts the field (docs/sync.md's table of reasons; median over the seeds, min-max in "
              "brackets; VQF 9D's runs): the gyro's and the magnetometer's frames apart and the most allowed, the field's heading "
              "variation smoothed over 0.2 s that repeats where the device returns (RMS, and its z against what noise and motion give; "
              "disturbed over 1 deg at z >= 3), its 95th percentile over time and against position (at most 4 deg whatever repeats)"
              ", the magnetometer offset's largest step (at most 4 uT) and where the first "
              "disturbed span starts (reference time), north's 1-sigma (at most 2 deg):", "",
              "| trial | frames apart, deg | allowed, deg | room-fixed heading, deg RMS | its z | heading p95, deg | offset step, uT | first disturbed span from, s | north 1-sigma, deg |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    def spread(values, digits=1):
        v = [x for x in values if x is not None and np.isfinite(x)]
        return f"{np.median(v):.{digits}f} ({min(v):.{digits}f}-{max(v):.{digits}f})" if v else "-"

    for trial in TRIALS:
        cs = [r["checks"] for r in doc["rows"] if (r["trial"], r["filter"], r["method"]) == (trial, "vqf9d", "physics")]
        lines.append(f"| {trial} | {spread([c['frames_deg'] for c in cs])} | {spread([c['allowed_deg'] for c in cs])} | "
                     f"{spread([c.get('room_fixed_deg') for c in cs], 2)} | {spread([c.get('room_fixed_z') for c in cs])} | "
                     f"{spread([c['heading_deg'] for c in cs])} | {spread([c['offset_step_uT'] for c in cs])} | "
                     f"{spread([c['disturbed_from_s'] for c in cs])} | {spread([c['north_deg'] for c in cs], 2)} |")
    stated = [r for r in doc["rows"] if r["status"] == "ok" and r.get("score_sigma_deg") is not None]
    lines += ["", "The score's own 1-sigma (`score_sigma`, every stated 1-sigma carried through the score, and a rig's disagreement with "
              "the recording) against how far the score is from the truth's, among the runs that passed: |vs truth| within 2 of it "
              "in " + ", ".join(f"{m} {sum(abs(r['vs_truth_deg']) <= 2 * r['score_sigma_deg'] for r in rs)} of {len(rs)}"
                                for m in ("physics", "rig") for rs in [[r for r in stated if r["method"] == m]] if rs) + "."]
    silent = [r for r in doc["rows"] if r["status"] == "ok" and abs(r["vs_truth_deg"]) > 1.0]
    rig = [r["vs_truth_deg"] for r in doc["rows"] if r["method"] == "rig"]
    lines += ["", f"Silently more than 1 deg off: {len(silent)} of {len(doc['rows'])} runs. The rig against the truth: "
              f"{min(rig):+.3f} to {max(rig):+.3f} deg (p95 of |difference| {np.percentile(np.abs(rig), 95):.3f}). ({seconds:.0f} s.)"]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    parser.add_argument("--rewrite", action="store_true", help="write failure_modes.md again from failure_modes.json, without running")
    args = parser.parse_args()
    if args.rewrite:  # the run's own provenance line is kept: the figures are that run's
        doc = json.loads((args.out / "failure_modes.json").read_text())
        old = [line for line in (args.out / "failure_modes.md").read_text().splitlines() if line.startswith(WRITTEN_BY)]
        if not old:
            raise SystemExit("failure_modes.md has no provenance line to keep: run the benchmark instead")
        (args.out / "failure_modes.md").write_text(markdown(doc, doc["seconds"]).rstrip("\n") + "\n\n" + old[-1] + "\n")
        return
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as work:
        doc = run(args.seeds, Path(work))
    doc["seconds"] = time.perf_counter() - t0
    text = markdown(doc, doc["seconds"])
    (args.out / "failure_modes.json").write_text(json.dumps(doc, indent=1) + "\n")
    write_result(args.out / "failure_modes.md", text)
    print(text)


if __name__ == "__main__":
    main()
