"""Where an alignment that fits a filter's attitudes puts q_body, against physics' gyro frame and its stated spreads.

Run: python bench/body_definition.py [--seeds N] [--out bench/results]

Physics defines the device frame as the gyro's (the orthonormal frame nearest its axes) and states two figures
for it: ``body_deg``, the 1-sigma of that frame's estimate, and ``body_definition_deg``, the largest disagreement
it measures between the gyro's frame and another sensor's (the accelerometer's tilt at rest, the magnetometer's
frame). An alignment that fits an estimator's attitudes defines the frame by what the filter sees (its tilt is
the accelerometer's): BROAD's own alignment, and imubench's fast method. This benchmark measures how far such an
alignment's q_body lies from physics', and how often each stated figure covers that distance:

* the virtual lab: trials B, gapfill and jitter (undisturbed free rotation; the WB-3 model's accelerometer and
  magnetometer are misaligned from its gyro by 0.5 deg per axis pair), seeds 0..N-1, the fast method on the
  WB-3 EKF's and VQF 9D's attitudes;
* BROAD (data/broad, on the corrected clock): the dataset's q_body (the identity) and the fast method's, on the
  trials where physics passes.

A figure that covers what it claims holds the distance on about 61 % of runs (a 1-sigma of a rotation's angle).
Writes body_definition.md.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from provenance import write_result
from real_validity import broad_session  # a BROAD trial on the corrected clock

from imubench.cli.main import main as cli
from imubench.core import rotations as rot
from imubench.pipeline.evaluation import evaluate
from imubench.pipeline.loading import load_session

REPO = Path(__file__).resolve().parents[1]
TRIALS = ("B", "gapfill", "jitter")
FILTERS = ("wb3", "vqf9d")
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _row(where: str, filt: str, against: str, q_other, physics) -> dict:
    u = physics.uncertainty
    return {"recording": where, "filter": filt, "against": against,
            "distance_deg": float(np.degrees(rot.angle_between(q_other, physics.q_body))),
            "body_deg": u["body_deg"], "definition_deg": u.get("body_definition_deg", math.nan),
            "gravity_deg": physics.diagnostics.get("gravity_to_vertical_deg"), "mag_frame_deg": physics.diagnostics.get("gyro_to_mag_frame_deg")}


def run(seeds: int) -> list[dict]:
    rows = []
    for path in sorted((REPO / "data" / "broad").glob("*.hdf5")):
        session = broad_session(path)
        for filt in FILTERS:
            physics = evaluate(session, method="physics", estimator=filt, mask="movement").devices["imu"].alignment
            if physics.status != "ok":
                continue
            fast = evaluate(session, method="fast", estimator=filt, mask="movement").devices["imu"].alignment
            if filt == FILTERS[0]:  # the dataset's frame is one for every filter
                rows.append(_row(f"BROAD {path.stem[:2]}", "-", "dataset", IDENTITY, physics))
            rows.append(_row(f"BROAD {path.stem[:2]}", filt, "fast", fast.q_body, physics))
    with tempfile.TemporaryDirectory() as work:
        for seed in range(seeds):
            for trial in TRIALS:
                folder = Path(work) / f"{trial}-{seed}"
                assert cli(["-q", "simulate", trial, "--out", str(folder), "--seed", str(seed)]) == 0
                session = load_session(folder, raw=True, only=["wb3"])
                for filt in FILTERS:
                    physics = evaluate(session, method="physics", estimator=filt).devices["wb3"].alignment
                    if physics.status != "ok":
                        continue
                    fast = evaluate(session, method="fast", estimator=filt).devices["wb3"].alignment
                    rows.append(_row(f"{trial} seed {seed}", filt, "fast", fast.q_body, physics))
            print(f"seed {seed} done", flush=True)
    return rows


def markdown(rows: list[dict], seeds: int, seconds: float) -> str:
    lines = ["# q_body as an attitude-fitting alignment defines it", "",
             f"`python bench/body_definition.py --seeds {seeds}` ({seconds:.0f} s). The distance (deg) from physics' q_body (the gyro's "
             "frame) to the q_body of an alignment that fits a filter's attitudes (BROAD's own, the fast method's), and how often "
             "physics' stated figures cover it: `body_deg` (the gyro frame's 1-sigma), `body_definition_deg` (the largest "
             "disagreement between the gyro's frame and the accelerometer's tilt at rest or the magnetometer's frame) and their "
             "hypot (what `real_validity.md` holds the dataset's q_body to). A 1-sigma of a rotation's angle covers about 61 %.", "",
             "| runs | n | distance median (min-max) | body_deg median | covered by body_deg | body_definition_deg median | "
             "covered by body_definition_deg | covered by the hypot |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    groups = [("BROAD, the dataset's q_body", lambda r: r["recording"].startswith("BROAD") and r["against"] == "dataset"),
              ("BROAD, the fast method's", lambda r: r["recording"].startswith("BROAD") and r["against"] == "fast"),
              (f"virtual lab ({', '.join(TRIALS)}; {seeds} seeds), the fast method's", lambda r: not r["recording"].startswith("BROAD"))]
    for name, keep in groups:
        rs = [r for r in rows if keep(r)]
        if not rs:
            continue
        dist = np.array([r["distance_deg"] for r in rs])
        body = np.array([r["body_deg"] for r in rs])
        definition = np.array([r["definition_deg"] for r in rs])
        both = np.hypot(body, definition)

        def share(sigma) -> str:
            inside = dist <= sigma
            return f"{int(inside.sum())} of {len(rs)} ({inside.mean():.0%})"

        lines.append(f"| {name} | {len(rs)} | {np.median(dist):.2f} ({dist.min():.2f}-{dist.max():.2f}) | {np.median(body):.3f} | {share(body)} | "
                     f"{np.median(definition):.2f} | {share(definition)} | {share(both)} |")
    lines += ["", "Per run:", "", "| recording | filter | against | distance | body_deg | accelerometer tilt | magnetometer frame | body_definition_deg |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        mag = "-" if r["mag_frame_deg"] is None else f"{r['mag_frame_deg']:.2f}"
        lines.append(f"| {r['recording']} | {r['filter']} | {r['against']} | {r['distance_deg']:.3f} | {r['body_deg']:.3f} | "
                     f"{r['gravity_deg']:.2f} | {mag} | {r['definition_deg']:.2f} |")
    lines += ["", "Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0."]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    t0 = time.perf_counter()
    rows = run(args.seeds)
    text = markdown(rows, args.seeds, time.perf_counter() - t0)
    write_result(args.out / "body_definition.md", text)
    print(text)


if __name__ == "__main__":
    main()
