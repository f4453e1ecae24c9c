"""Real-data validity: every method on the BROAD trials in data/broad against the dataset's own alignment.

Run: python bench/real_validity.py [--out bench/results]

BROAD's optical attitude is the IMU sensor frame's in an ENU world, synchronised and aligned by the dataset's
authors (q_body identity, clock offset 0, no drift; for an estimator in convention c, q_world the fixed rotation
from c into ENU). Its optical stream is 1/240 s early against the gyro (docs/sync.md): every run here is on
the corrected clock (``--reference-delay broad``), so that the claim to compare with is offset 0.

Per trial (02, 07: undisturbed rotation; 10: slow translation, little rotation; 16: fast translation, the magnetometer
barely turning; 30: a magnet fixed near the path), filter (VQF 9D, the WB-3 EKF) and method (none: the dataset's alignment; physics; rig: calibrated on
another undisturbed rotation trial, 07 for 02 and 02 for the rest; fast): the total RMSE over ``movement``
and its difference from the dataset's, the status and why, the flags and data-health checks, and for physics
and the rig each parameter's deviation from the dataset's (offset ms, q_body and q_world deg) with its stated
1-sigma. The coverage line counts how often |deviation| <= 1-sigma among the runs that passed (a 1-sigma
that holds what it says covers 68 %; the issue asks for 60 % at least). Writes real_validity.md and .json.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from provenance import write_result

from imubench.core import earth
from imubench.core import rotations as rot
from imubench.io import broad
from imubench.pipeline.evaluation import AlignOptions, calibrate, evaluate
from imubench.pipeline.loading import load_session

REPO = Path(__file__).resolve().parents[1]
FILTERS = ("vqf9d", "wb3")
METHODS = ("none", "physics", "rig", "fast")
DELAY = broad.OPTICAL_DELAY_S


def broad_session(path: Path):
    return load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True, reference_delay_s=DELAY)


def _dataset_world(parent: str) -> np.ndarray:
    """The dataset's q_world for an estimator whose earth frame is ``parent``: its convention into ENU."""
    return rot.multiply(rot.conjugate(earth.q_world_earth("enu", 0.0)), earth.q_world_earth(earth.convention_of(parent), 0.0))


def _short(reasons) -> str:
    return ", ".join(dict.fromkeys(r.split(":")[0] for r in reasons if not r.startswith(("latency_not_declared", "fix"))))


def run() -> dict:
    paths = sorted((REPO / "data" / "broad").glob("*.hdf5"))
    sessions = {p.stem[:2]: broad_session(p) for p in paths}
    rigs = {key: calibrate(sessions[key]) for key in ("02", "07")}
    rows = []
    for path in paths:
        key = path.stem[:2]
        session = sessions[key]
        rig = rigs["07" if key == "02" else "02"]
        for name in FILTERS:
            base = None
            for method in METHODS:
                start = time.perf_counter()
                result = evaluate(session, method=method, estimator=name, mask="movement",
                                  options=AlignOptions(rig=rig if method == "rig" else None))
                wall = time.perf_counter() - start
                dev = result.devices["imu"]
                total = dev.errors.total_rmse_deg
                if method == "none":
                    base = total
                row = {"trial": path.stem, "filter": name, "method": method, "total_rmse_deg": total, "vs_dataset_deg": total - base,
                       "status": dev.status, "wall_s": wall, "health": sorted({f.check for f in result.health} - {"reference_clock"})}
                al = dev.alignment
                if al is not None:
                    row["failure"] = _short(al.failure)
                    row["flags"] = _short(al.flags)
                    row["offset_ms"] = al.offset_s * 1e3
                    row["offset_sigma_ms"] = al.uncertainty.get("offset_s", math.nan) * 1e3
                    row["body_deg"] = float(np.degrees(rot.angle_between(al.q_body, [1.0, 0.0, 0.0, 0.0])))
                    row["body_sigma_deg"] = al.uncertainty.get("body_deg", math.nan)
                    row["body_definition_deg"] = al.uncertainty.get("body_definition_deg", math.nan)
                    row["world_deg"] = float(np.degrees(rot.angle_between(al.q_world, _dataset_world(dev.attitude.parent))))
                    row["world_sigma_deg"] = al.uncertainty.get("world_deg", math.nan)
                    # q_world split as an earth frame is built: north about the dataset's up, and the up itself
                    north, tilt = earth.heading_and_tilt_deg(al.q_world, _dataset_world(dev.attitude.parent), earth.convention_of(dev.attitude.parent))
                    row["north_deg"], row["north_sigma_deg"] = north, al.uncertainty.get("world_deg", math.nan)
                    row["tilt_deg"], row["tilt_sigma_deg"] = tilt, al.uncertainty.get("tilt_deg", math.nan)
                    if dev.score_sigma is not None:
                        row["score_sigma_deg"] = dev.score_sigma.total_deg
                    if "mag_delay" in row["flags"]:
                        row["mag_delay_ms"] = al.diagnostics["mag_delay_s"] * 1e3
                    if method == "physics":  # what physics measured of the field, the delay and gravity
                        d = al.diagnostics
                        row["field"] = {"heading_deg": d.get("field_heading_deg"), "dip_deg": d.get("field_dip_deg"),
                                        "strength_uT": d.get("field_strength_uT"),
                                        "mag_delay_ms": None if d.get("mag_delay_s") is None else d["mag_delay_s"] * 1e3,
                                        "mag_delay_sigma_ms": None if d.get("mag_delay_sigma_s") is None else d["mag_delay_sigma_s"] * 1e3,
                                        "north_shift_with_mag_delay_deg": d.get("north_shift_with_mag_delay_deg"),
                                        "gravity_to_vertical_deg": d.get("gravity_to_vertical_deg"),
                                        "frames_deg": d.get("gyro_to_mag_frame_deg"),
                                        "frames_allowed_deg": d.get("gyro_to_mag_frame_allowed_deg"),
                                        "heading_variation_deg": d.get("field_heading_variation_deg"),
                                        "room_fixed_deg": d.get("field_room_fixed_deg"), "room_fixed_z": d.get("field_room_fixed_z"),
                                        "offset_change_uT": d.get("mag_offset_change_uT"),
                                        "north_sigma_deg": al.uncertainty.get("world_deg", math.nan)}
                rows.append(row)
                print(f"{path.stem[:2]} {name:6s} {method:8s} {total:6.2f} ({total - base:+.2f}) {dev.status:6s} {row.get('failure', '')}",
                      flush=True)
    return {"rows": rows, "rigs": {k: Path(r.recording).name for k, r in rigs.items()}, "coverage": _coverage(rows)}


def _coverage(rows) -> dict:
    out = {}
    for method in ("physics", "rig"):
        for param in ("offset", "body", "north", "tilt"):
            unit = "ms" if param == "offset" else "deg"
            held = [r for r in rows if r["method"] == method and r["status"] == "ok" and math.isfinite(r.get(f"{param}_sigma_{unit}", math.nan))]
            inside = [abs(r[f"{param}_{unit}"]) <= r[f"{param}_sigma_{unit}"] for r in held]
            twice = [abs(r[f"{param}_{unit}"]) <= 2 * r[f"{param}_sigma_{unit}"] for r in held]
            out[f"{method}.{param}"] = {"runs": len(held), "covered": int(sum(inside)), "fraction": float(np.mean(inside)) if held else math.nan,
                                        "covered_2": int(sum(twice))}
        # the dataset's body frame is its own definition: against it, q_body's 1-sigma with how far the other sensors put the frame
        held = [r for r in rows if r["method"] == method and r["status"] == "ok" and math.isfinite(r.get("body_definition_deg", math.nan))]
        inside = [r["body_deg"] <= math.hypot(r["body_sigma_deg"], r["body_definition_deg"]) for r in held]
        out[f"{method}.body, another definition"] = {"runs": len(held), "covered": int(sum(inside)),
                                                     "fraction": float(np.mean(inside)) if held else math.nan}
    return out


def markdown(doc: dict, seconds: float) -> str:
    lines = ["# Real-data validity: every method on BROAD against the dataset's own alignment", "",
             "`python bench/real_validity.py`. Every run on the corrected clock (`--reference-delay broad`: BROAD's optical stream is "
             "1/240 s early). Total RMSE over `movement` (deg) and its difference from the dataset's alignment (`none`); the status "
             "and why it failed; flags and data-health checks (besides `latency_not_declared` and `reference_clock`); for physics "
             f"and the rig (calibrated on {doc['rigs']['02']} for the others, on {doc['rigs']['07']} for trial 02) the deviation "
             "from the dataset's alignment of the offset (ms), q_body and q_world (deg), each with its stated 1-sigma.", "",
             "| trial | filter | method | total | vs dataset | score 1-sigma | status | why / flags / health | offset +- 1-sigma | q_body +- 1-sigma | north +- 1-sigma | vertical +- 1-sigma |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in doc["rows"]:
        why = " / ".join(x for x in (r.get("failure", ""), r.get("flags", ""), ", ".join(r["health"])) if x)
        sigma = r.get("score_sigma_deg")
        cells = [f"{r['trial'][:2]}", r["filter"], r["method"], f"{r['total_rmse_deg']:.2f}", f"{r['vs_dataset_deg']:+.2f}",
                 "-" if sigma is None else f"{sigma:.2f}", r["status"], why or "-"]
        for param, unit in (("offset", "ms"), ("body", "deg"), ("north", "deg"), ("tilt", "deg")):
            v, s = r.get(f"{param}_{unit}"), r.get(f"{param}_sigma_{unit}")
            cells.append("-" if v is None or r["method"] in ("none", "fast") else f"{v:+.2f} +- {s:.2f}" if math.isfinite(s) else f"{v:+.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Coverage of the stated 1-sigma (|deviation| within 1 and within 2 of it, among runs with status ok; north is q_world's "
              "heading about the dataset's up, the vertical the angle between the two ups; `another definition`: q_body "
              "against hypot(its 1-sigma, `body_definition_deg`), how far the other sensors put the device frame, for an alignment "
              "that defines the frame otherwise, as the dataset's does):", ""]
    lines += [f"- {k}: {v['covered']} of {v['runs']} ({v['fraction']:.0%})" + (f", within 2: {v['covered_2']}" if "covered_2" in v else "")
              for k, v in doc["coverage"].items() if v["runs"]]
    passed = [r for r in doc["rows"] if r["method"] == "physics" and r["status"] == "ok"]
    silent = {m: [r for r in doc["rows"] if r["method"] == m and r["status"] == "ok" and abs(r["vs_dataset_deg"]) > 1.0] for m in ("physics", "rig")}
    rig = [r["vs_dataset_deg"] for r in doc["rows"] if r["method"] == "rig" and r["status"] == "ok"]
    lines += ["", f"Physics: {len(passed)} of {sum(r['method'] == 'physics' for r in doc['rows'])} runs pass, all within "
              f"{max(abs(r['vs_dataset_deg']) for r in passed):.2f} deg of the dataset's score; {len(silent['physics'])} silently (status ok) more "
              f"than 1 deg off. Rig: {sum(r['method'] == 'rig' and r['status'] == 'ok' for r in doc['rows'])} of "
              f"{sum(r['method'] == 'rig' for r in doc['rows'])} pass, {min(rig):+.2f} to {max(rig):+.2f} deg from the dataset's score; "
              f"{len(silent['rig'])} silently more than 1 deg off.", "", _ranges(doc["rows"]),
              "", *_physics_table(doc["rows"]),
              "", f"({seconds:.0f} s.) Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0."]
    return "\n".join(lines) + "\n"


def _physics_table(rows) -> list[str]:
    """What physics measured on each trial where it passed (VQF 9D's run; the raw IMU's, the same for every filter):
    the field, the magnetometer's delay against the gyro with the move of north that declaring it would make, and
    gravity at rest against the reference vertical through physics' q_body."""
    out = ["Physics' own measurements where it passed (the raw IMU's, the same with either filter):", "",
           "| trial | field heading deg | dip deg | strength uT | mag_delay ms | north moved by declaring it, deg | gravity to vertical, deg |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if r["method"] == "physics" and r["filter"] == FILTERS[0] and r["status"] == "ok":
            f = r["field"]
            out.append(f"| {r['trial'][:2]} | {f['heading_deg']:.1f} | {f['dip_deg']:.1f} | {f['strength_uT']:.1f} | "
                       f"{f['mag_delay_ms']:.2f} +- {f['mag_delay_sigma_ms']:.2f} | {f['north_shift_with_mag_delay_deg']:+.2f} | "
                       f"{f['gravity_to_vertical_deg']:.2f} |")
    out += ["", "What physics checks before it trusts the field, on every trial (VQF 9D's run; docs/sync.md's table of reasons): the "
            "gyro's and the magnetometer's frames apart (and the most allowed, 3 x their combined 1-sigma), the field's heading "
            "variation smoothed over 0.2 s that repeats where the device returns (RMS and its z against what noise and motion give; "
            "disturbed over 1 deg at z >= 3), its 95th percentile over time and against position (at most 4 deg whatever repeats)"
            ", the magnetometer offset's largest step (at most 4 uT), north's 1-sigma (at most 2 deg), and the status:", "",
            "| trial | frames apart, deg (allowed) | room-fixed heading, deg RMS (z) | heading p95, deg | offset step, uT | north 1-sigma, deg | status |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    def num(v) -> str:
        return "-" if v is None or not math.isfinite(v) else f"{v:.1f}"

    for r in rows:
        if r["method"] == "physics" and r["filter"] == FILTERS[0]:
            f = r["field"]
            out.append(f"| {r['trial'][:2]} | {num(f['frames_deg'])} ({num(f['frames_allowed_deg'])}) | "
                       f"{'-' if f.get('room_fixed_deg') is None else format(f['room_fixed_deg'], '.2f')} ({num(f.get('room_fixed_z'))}) | "
                       f"{num(f['heading_variation_deg'])} | "
                       f"{num(f['offset_change_uT'])} | {num(f['north_sigma_deg'])} | {r['status']}{' (' + r['failure'] + ')' if r['failure'] else ''} |")
    return out


def _ranges(rows) -> str:
    """The spans the README quotes: over the runs that passed, the rig's clock from the corrected one, q_body from
    the dataset's (the gyro's frame against the dataset's body frame), and the magnetometer delays that physics
    flagged."""
    ok = [r for r in rows if r["status"] == "ok"]
    clock = [abs(r["offset_ms"]) for r in ok if r["method"] == "rig"]
    body = [r["body_deg"] for r in ok if r["method"] in ("physics", "rig")]
    mag = [r["mag_delay_ms"] for r in ok if "mag_delay_ms" in r]
    trials = sorted({r["trial"][:2] for r in ok if "mag_delay_ms" in r})
    failed = sorted({(r["trial"][:2], round(r["mag_delay_ms"], 1)) for r in rows if r["status"] != "ok" and "mag_delay_ms" in r})
    return (f"Over the runs that passed: the rig's clock {min(clock):.2f}-{max(clock):.2f} ms from the corrected one; q_body "
            f"{min(body):.2f}-{max(body):.2f} deg from the dataset's; `mag_delay` {min(mag):.1f}-{max(mag):.1f} ms, on trials "
            f"{', '.join(trials)}" + "".join(f" (and {v:.1f} ms on {t}, which failed)" for t, v in failed) + ".")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    t0 = time.perf_counter()
    doc = run()
    seconds = time.perf_counter() - t0
    doc["seconds"] = seconds
    (args.out / "real_validity.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    text = markdown(doc, seconds)
    write_result(args.out / "real_validity.md", text)
    print(text)


if __name__ == "__main__":
    main()
