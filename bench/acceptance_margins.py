"""The acceptance tests' figures on good fits and on a device from another recording (docs/results.md's table).

    python bench/acceptance_margins.py --seeds 3

Good fits: the virtual lab's trials A-D (``--seeds`` seeds; the WB-3 through its EKF, and the InertiaCube3's
own attitude) with the fast method, and with physics for the WB-3's raw data; BROAD 02 and 07 (VQF 9D) with
both. Another recording: the same, each reference scored against the devices of the next seed's trial (the
virtual lab) or of the other BROAD trial. Per acceptance figure (``imubench.sync.Acceptance``): its range over
the runs, and how many runs its test failed. Writes bench/results/acceptance_margins.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

from provenance import write_result

from imubench.io import broad
from imubench.pipeline.evaluation import evaluate
from imubench.pipeline.loading import load_session
from imubench.pipeline.session import Session
from imubench.sim import load_trial, simulate
from imubench.sync.alignment import Acceptance

REPO = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "acceptance_margins.md"
#: (the test's name in a failure, how its figure is read from an alignment, unit, the test as docs/results.md states it)
FIGURES = (
    ("peak_correlation", lambda al: al.diagnostics.get("peak_correlation"), "", f"< {Acceptance.min_peak_correlation:g}"),
    ("clock", lambda al: _ms(al.uncertainty.get("offset_s")), "ms", f"> {Acceptance.max_offset_sigma_s * 1e3:g} ms + half a sample interval"),
    ("residual", lambda al: al.diagnostics.get("residual_rms_deg") if al.method == "fast" else None, "deg",
     f"> {Acceptance.max_residual_deg:g} deg (fast)"),
    ("inliers", lambda al: al.diagnostics.get("inlier_fraction") if al.method == "fast" else None, "", f"< {Acceptance.min_inlier_fraction:g} (fast)"),
    ("gyro_residual", lambda al: al.diagnostics.get("gyro_residual_rms_rad_s"), "rad/s", f"> {Acceptance.max_gyro_residual_rad_s:g} rad/s (physics)"),
)


def _ms(seconds):
    return None if seconds is None or not math.isfinite(seconds) else seconds * 1e3


def _runs(seeds: int):
    """(case, label, session, device, estimator, method) for every good fit and every foreign device."""
    sims = {(t, s): simulate(load_trial(t), s) for t in "ABCD" for s in range(seeds + 1)}
    for t in "ABCD":
        for s in range(seeds):
            own = Session.from_simulation(sims[(t, s)])
            other = Session.from_simulation(sims[(t, s + 1)])
            foreign = dataclasses.replace(own, devices=other.devices, truth=None, latency_s=other.latency_s)
            for case, session in (("good", own), ("another recording", foreign)):
                yield case, f"{t} seed {s}", session, "wb3", "wb3", ("fast", "physics")
                yield case, f"{t} seed {s}", session, "ic3", None, ("fast",)
    paths = {k: REPO / "data" / "broad" / f"{k}.hdf5" for k in ("02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B")}
    names = list(paths)
    for ref, dev in ((names[0], names[0]), (names[1], names[1]), (names[0], names[1]), (names[1], names[0])):
        session = load_session(reference=f"{paths[ref]}#optical", devices=[("imu", f"{paths[dev]}#imu")], raw=True,
                               reference_delay_s=broad.OPTICAL_DELAY_S)
        yield ("good" if ref == dev else "another recording"), f"BROAD {ref[:2]} / {dev[:2]}", session, "imu", "vqf9d", ("fast", "physics")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    start = time.perf_counter()
    values: dict[tuple[str, str], list[float]] = {}
    failed: dict[tuple[str, str], int] = {}
    runs: dict[str, int] = {}
    for case, label, session, device, estimator, methods in _runs(args.seeds):
        one = dataclasses.replace(session, devices={device: session.devices[device]},
                                  latency_s={k: v for k, v in session.latency_s.items() if k == device})
        for method in methods:
            al = evaluate(one, method=method, estimator=estimator).devices[device].alignment
            runs[case] = runs.get(case, 0) + 1
            for name, read, _, _ in FIGURES:
                v = read(al)
                if v is None or not math.isfinite(v):
                    continue
                values.setdefault((case, name), []).append(float(v))
                failed[(case, name)] = failed.get((case, name), 0) + any(r.startswith(f"{name}:") for r in al.failure)
            print(case, label, device, method, al.status, flush=True)
    lines = ["# The acceptance tests' figures: good fits and a device from another recording", "",
             f"`python bench/acceptance_margins.py --seeds {args.seeds}` ({time.perf_counter() - start:.0f} s): good fits are the virtual "
             f"lab's trials A-D ({args.seeds} seeds; the WB-3 EKF with fast and physics, the InertiaCube3 with fast) and BROAD 02 and 07 "
             "(VQF 9D, fast and physics); another recording scores each reference against the next seed's devices, or the other "
             f"BROAD trial's. Runs: {runs.get('good', 0)} good, {runs.get('another recording', 0)} with another recording's device. "
             "Each figure's range over the runs that report it, and how many of them its test fails.", "",
             "| figure | test | good fits: range | good fits failed | another recording: range | another recording failed |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, _, unit, test in FIGURES:
        cells = []
        for case in ("good", "another recording"):
            v = values.get((case, name), [])
            digits = 3 if unit in ("", "rad/s") else 2
            cells += [f"{min(v):.{digits}f}-{max(v):.{digits}f} {unit}".strip() if v else "-",
                      f"{failed.get((case, name), 0)} of {len(v)}"]
        lines.append(f"| `{name}` | fails {test} | " + " | ".join(cells) + " |")
    lines += ["", "Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0."]
    write_result(RESULTS, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
