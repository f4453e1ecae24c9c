"""Damaged and hostile inputs through the command line, as a careless or hostile user would give them (issue 14).

    python bench/robustness_audit.py [--timeout 120]

Each case writes a damaged copy of a simulated recording (or a hostile argument) and runs
``imubench`` on it in its own process, with a timeout. A case is one of

* ``refused``: exit 2 with one line naming a file (the project error);
* ``flagged``: exit 0 or 3 and the damage is reported (a data-health finding, a failed alignment,
  a frame conversion);
* ``accepted``: exit 0, nothing reported, and the score within 0.05 deg of the undamaged one;
* ``SILENT``: exit 0, nothing reported, and a different score (a silently wrong number);
* ``TRACEBACK`` (exit 1 or a Python traceback) or ``HANG`` (the timeout).

Writes bench/results/robustness_audit.md; the goal is no SILENT, TRACEBACK or HANG.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from provenance import write_result

RESULTS = Path(__file__).parent / "results" / "robustness_audit.md"
EXE = [sys.executable, "-m", "imubench.cli.main"]
BROAD = Path(__file__).resolve().parents[1] / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"


def imubench(*args: str, timeout: float) -> tuple[int | None, str, str]:
    try:
        p = subprocess.run([*EXE, *args], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "", ""
    return p.returncode, p.stdout, p.stderr


def copy(src: Path, dst: Path) -> Path:
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    return dst


def edit_lines(path: Path, header: str, row: int, fn: Callable[[list[str]], list[str]]) -> None:
    lines = path.read_text().splitlines()
    k = next(i for i, t in enumerate(lines) if t.startswith(header)) + row
    lines[k] = ",".join(fn(lines[k].split(",")))
    path.write_text("\n".join(lines) + "\n")


def cut(path: Path, fraction: float) -> None:
    text = path.read_text()
    k = int(len(text) * fraction)
    while text[k - 1] in "\n,":
        k += 1
    path.write_text(text[:k])


def set_cell(j: int, value: str) -> Callable[[list[str]], list[str]]:
    def fn(cells: list[str]) -> list[str]:
        cells[j] = value
        return cells
    return fn


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--work", type=Path, default=Path("out/robustness_audit"))
    args = ap.parse_args()
    work = args.work.resolve()
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    start = time.perf_counter()
    to = args.timeout
    for trial in ("A", "D"):
        assert imubench("-q", "simulate", trial, "--out", str(work / trial), timeout=to)[0] == 0
    assert imubench("-q", "simulate", "B", "--out", str(work / "satB"), "--set", "wb3.gyro_range_deg_s=[300, 300, 200]", timeout=to)[0] == 0
    a = work / "A"
    ic3 = ["--only", "ic3", "--method", "fast"]
    wb3 = ["--only", "wb3", "--filter", "wb3", "--method", "fast"]
    cases: list[tuple[str, Callable[[Path], list[str]]]] = []

    def case(name: str):
        def register(fn: Callable[[Path], list[str]]):
            cases.append((name, fn))
            return fn
        return register

    for f, dev in (("ic3.ic3.csv", ic3), ("vicon.csv", ic3), ("wb3.can.csv", wb3)):
        for frac in (0.1, 0.5, 0.9):
            @case(f"{f} cut at {frac:.0%}")
            def _(d, f=f, frac=frac, dev=dev):
                cut(d / f, frac)
                return ["score", str(d), *dev]
    for value in ("200", "1e308", "-90.5", "nan", "inf"):
        @case(f"InertiaCube3 pitch {value}")
        def _(d, value=value):
            edit_lines(d / "ic3.ic3.csv", "host_time_s", 100, set_cell(2, value))
            return ["score", str(d), *ic3]

    @case("InertiaCube3 angles in radians")
    def _(d):
        lines = (d / "ic3.ic3.csv").read_text().splitlines()
        k = next(i for i, t in enumerate(lines) if t.startswith("host_time_s"))
        rows = [",".join([c[0], *(repr(float(np.radians(float(v)))) for v in c[1:])]) for c in (t.split(",") for t in lines[k + 1:])]
        (d / "ic3.ic3.csv").write_text("\n".join(lines[: k + 1] + rows) + "\n")
        return ["score", str(d), *ic3]

    for t in ("1e308", "-1e308", "1.7e18"):
        @case(f"InertiaCube3 timestamp {t}")
        def _(d, t=t):
            edit_lines(d / "ic3.ic3.csv", "host_time_s", 50, set_cell(0, t))
            return ["score", str(d), *ic3]
    for value in ("1e12", "nan", "abc"):
        @case(f"Vicon coordinate {value}")
        def _(d, value=value):
            edit_lines(d / "vicon.csv", "Frame,", 300, set_cell(3, value))
            return ["score", str(d), *ic3]

    @case("Vicon frame number 1e300")
    def _(d):
        edit_lines(d / "vicon.csv", "Frame,", 300, set_cell(0, "1e300"))
        return ["score", str(d), *ic3]
    for rate in ("1e-300", "0", "-100", "1e300"):
        @case(f"Vicon frame rate {rate}")
        def _(d, rate=rate):
            lines = (d / "vicon.csv").read_text().splitlines()
            k = next(i for i, t in enumerate(lines) if t.strip(",") == "Trajectories") + 1
            lines[k] = rate
            (d / "vicon.csv").write_text("\n".join(lines) + "\n")
            return ["score", str(d), *ic3]

    @case("Vicon markers swapped for 5 frames")
    def _(d):
        lines = (d / "vicon.csv").read_text().splitlines()
        k = next(i for i, t in enumerate(lines) if t.startswith("Frame,")) + 2 + 1000
        for i in range(k, k + 5):
            c = lines[i].split(",")
            c[2:5], c[5:8] = c[5:8], c[2:5]
            lines[i] = ",".join(c)
        (d / "vicon.csv").write_text("\n".join(lines) + "\n")
        return ["score", str(d), *ic3]
    for key, value in (("offset_s", '"0.5"'), ("offset_s", "null"), ("q_body_wxyz", '"1,0,0,0"'), ("drift_ppm", "[]")):
        @case(f"truth.json {key} = {value}")
        def _(d, key=key, value=value):
            doc = json.loads((d / "truth.json").read_text())
            doc["devices"]["ic3"][key] = json.loads(value)
            (d / "truth.json").write_text(json.dumps(doc))
            return ["score", str(d), "--only", "ic3", "--method", "truth"]
    for f in ("manifest.json", "truth.json"):
        @case(f"{f} nested 100,000 deep")
        def _(d, f=f):
            (d / f).write_text("[" * 100_000 + "]" * 100_000)
            return ["score", str(d), *ic3]

    @case("--alignment nested 100,000 deep")
    def _(d):
        (d / "deep.json").write_text("{\"a\":" * 100_000 + "1" + "}" * 100_000)
        return ["score", str(d), *ic3, "--alignment", str(d / "deep.json")]
    for target in ("../A/vicon.csv", "/etc/passwd", "/proc/self/environ"):
        @case(f"manifest reference {target}")
        def _(d, target=target):
            doc = json.loads((d / "manifest.json").read_text())
            doc["reference"]["file"] = target
            (d / "manifest.json").write_text(json.dumps(doc))
            return ["score", str(d), *ic3]

    @case("a named pipe as the InertiaCube3 log")
    def _(d):
        (d / "ic3.ic3.csv").unlink()
        os.mkfifo(d / "ic3.ic3.csv")
        return ["score", str(d), *ic3]
    for name, data in (("empty", b""), ("binary garbage", bytes(range(256)) * 20), ("UTF-16", "host_time_s,yaw_deg\n".encode("utf-16"))):
        @case(f"InertiaCube3 log {name}")
        def _(d, data=data):
            (d / "ic3.ic3.csv").write_bytes(data)
            return ["score", str(d), *ic3]
    for kind in ("duplicated", "decreasing"):
        @case(f"InertiaCube3 timestamps {kind}")
        def _(d, kind=kind):
            lines = (d / "ic3.ic3.csv").read_text().splitlines()
            k = next(i for i, t in enumerate(lines) if t.startswith("host_time_s")) + 200
            prev = float(lines[k - 1].split(",")[0])
            edit_lines(d / "ic3.ic3.csv", "host_time_s", 200, set_cell(0, repr(prev if kind == "duplicated" else prev - 1)))
            return ["score", str(d), *ic3]

    @case("InertiaCube3 from another recording")
    def _(d):
        shutil.copy(work / "D" / "ic3.ic3.csv", d / "ic3.ic3.csv")
        return ["score", str(d), *ic3]

    @case("WB-3 CAN log missing 5 s of frames")
    def _(d):
        lines = (d / "wb3.can.csv").read_text().splitlines()
        keep = [lines[0]] + [t for t in lines[1:] if not 30.0 < float(t.split(",")[0]) < 35.0]
        (d / "wb3.can.csv").write_text("\n".join(keep) + "\n")
        return ["score", str(d), *wb3]

    @case("WB-3 CAN log host clock jumps 1e6 s")
    def _(d):
        lines = (d / "wb3.can.csv").read_text().splitlines()
        out = [lines[0]] + [",".join([repr(float(c[0]) + (1e6 if float(c[0]) > 50 else 0)), *c[1:]]) for c in (t.split(",") for t in lines[1:])]
        (d / "wb3.can.csv").write_text("\n".join(out) + "\n")
        return ["score", str(d), *wb3]

    @case("WB-3 CAN log in epoch time (+1.7e9 s)")
    def _(d):
        lines = (d / "wb3.can.csv").read_text().splitlines()
        out = [lines[0]] + [",".join([repr(float(c[0]) + 1.7e9), *c[1:]]) for c in (t.split(",") for t in lines[1:])]
        (d / "wb3.can.csv").write_text("\n".join(out) + "\n")
        doc = json.loads((d / "manifest.json").read_text())
        del doc["truth"]  # a real recording: the truth of the zero-based times no longer holds
        (d / "manifest.json").write_text(json.dumps(doc))
        return ["score", str(d), *wb3]

    @case("WB-3 gyro saturated (trial B, 300 deg/s range)")
    def _(d):
        return ["score", str(work / "satB"), *wb3]

    @case("BROAD WB-3 EKF (NWU) against ENU with --align none")
    def _(d):
        return ["score", "--reference", f"{BROAD}#optical", "--device", f"imu={BROAD}#imu", "--filter", "wb3", "--method", "none"]

    @case("BROAD sampling rate 1e308")
    def _(d):
        import h5py

        shutil.copy(BROAD, d / "b.hdf5")
        with h5py.File(d / "b.hdf5", "r+") as f:
            f.attrs["sampling_rate"] = 1e308
        return ["score", "--reference", f"{d / 'b.hdf5'}#optical", "--device", f"imu={d / 'b.hdf5'}#imu", "--filter", "vqf9d",
                "--method", "fast"]

    @case("score --json into a missing folder with GA+DTW")
    def _(d):
        return ["score", str(d), "--only", "ic3", "--method", "ga-dtw", "--json", str(d / "missing" / "x.json")]

    @case("simulate --out FILE --force")
    def _(d):
        return ["simulate", "A", "--out", str(d / "vicon.csv"), "--force"]

    @case("simulate --force over a folder that is not a recording")
    def _(d):
        (d / "manifest.json").unlink()
        return ["simulate", "A", "--out", str(d), "--force"]

    @case("estimate --out DIR --force")
    def _(d):
        return ["estimate", str(d / "wb3.can.csv"), "--filter", "wb3", "--out", str(d), "--force"]
    for text, name in (('trials = ["A"]\nseeds = 3000000\nestimators = ["wb3"]\nmethods = ["truth"]\n', "seeds = 3000000"),
                       ('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["truth"]\n[params]\nwb3 = [{x = 1979-05-27}]\n', "a TOML date")):
        @case(f"batch with {name}")
        def _(d, text=text):
            (d / "grid.toml").write_text(text)
            return ["batch", str(d / "grid.toml"), "--out", str(d / "batch")]

    # issue 22, point 9: what an audit of 414 damaged inputs still found
    @case("a symlink loop in the recording folder")
    def _(d):
        (d / "vicon.csv").unlink()
        (d / "vicon.csv").symlink_to("loop.csv")
        (d / "loop.csv").symlink_to("vicon.csv")
        return ["score", str(d), *ic3]

    @case("a manifest with a device given twice")
    def _(d):
        text = (d / "manifest.json").read_text()
        doc = json.loads(text)
        entry = json.dumps(doc["devices"]["ic3"])
        (d / "manifest.json").write_text(text.replace('"devices": {', '"devices": {"ic3": ' + entry.replace("ic3.ic3.csv", "wb3.can.csv") + ", ", 1))
        return ["score", str(d), *ic3]

    @case("a BROAD file with an integer-typed gyro")
    def _(d):
        import h5py

        shutil.copy(BROAD, d / "broad.hdf5")
        with h5py.File(d / "broad.hdf5", "r+") as f:
            gyr = np.round(f["imu_gyr"][()] * 1000).astype(np.int16)
            del f["imu_gyr"]
            f["imu_gyr"] = gyr
        return ["score", "--reference", f"{d}/broad.hdf5#optical", "--device", f"imu={d}/broad.hdf5#imu", "--filter", "vqf9d",
                "--method", "physics", "--mask", "movement"]

    @case("a blank line in the middle of the Vicon data")
    def _(d):
        lines = (d / "vicon.csv").read_text().splitlines(keepends=True)
        (d / "vicon.csv").write_text("".join(lines[: len(lines) // 2] + ["\n"] + lines[len(lines) // 2 :]))
        return ["score", str(d), *ic3]

    @case("batch params for an estimator the grid does not run")
    def _(d):
        (d / "grid.toml").write_text('trials = ["A"]\nestimators = ["wb3"]\nmethods = ["truth"]\n[params]\nvqf9d = [{tauAcc = 2.0}]\n')
        return ["batch", str(d / "grid.toml"), "--out", str(d / "batch")]

    @case("emulate wb3 on a bus that does not exist")
    def _(d):
        return ["emulate", "wb3", "--interface", "socketcan", "--channel", "nosuchcan0", "--trial", "A"]

    # the undamaged scores, to tell accepted from silently wrong
    baseline = {}
    for key, dev in (("ic3", ic3), ("wb3", wb3)):
        code, out, err = imubench("-q", "score", str(a), *dev, "--json", str(work / f"base_{key}.json"), timeout=to)
        assert code == 0, err
        baseline[key] = json.loads((work / f"base_{key}.json").read_text())["devices"][key]["total_rmse_deg"]
    rows, counts = [], {}
    for i, (name, make) in enumerate(cases):
        d = copy(a, work / f"case{i:02d}")
        argv = make(d)
        if argv[0] == "score" and "--json" not in argv:
            argv = [*argv, "--json", str(d / "out.json")]
        code, out, err = imubench("-q", *argv, timeout=to)
        verdict, detail = classify(code, err, d / "out.json", baseline)
        counts[verdict] = counts.get(verdict, 0) + 1
        rows.append(f"| {name} | {code} | {verdict} | {detail.replace('|', '/')[:160]} |")
        print(f"{verdict:9s} {name}: {detail[:120]}", flush=True)
    wall = time.perf_counter() - start
    summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    text = "\n".join([f"# Robustness audit: {len(cases)} damaged or hostile inputs", "",
                      f"`python bench/robustness_audit.py`: {summary} ({wall:.0f} s).", "",
                      "| case | exit | verdict | what imubench said |", "| --- | --- | --- | --- |", *rows]) + "\n"
    write_result(RESULTS, text)
    print(summary)


def classify(code: int | None, err: str, out_json: Path, baseline: dict[str, float]) -> tuple[str, str]:
    if code is None:
        return "HANG", "timeout"
    if "Traceback" in err or code not in (0, 2, 3, 130):
        return "TRACEBACK", err.strip().splitlines()[-1] if err.strip() else f"exit {code}"
    if code == 2:
        line = err.strip().splitlines()[-1] if err.strip() else ""
        return ("refused" if "imubench: error:" in line else "UNCLEAR"), line.removeprefix("imubench: error: ")
    if not out_json.exists():
        return ("flagged" if code == 3 else "accepted"), err.strip()[:160]
    doc = json.loads(out_json.read_text())
    devices = doc["devices"]
    failed = [n for n, d in devices.items() if d["status"] != "ok"]
    health = doc.get("data_health", [])
    converted = [d["frames"].get("converted") for d in devices.values() if d["frames"].get("converted")]
    if failed or health or converted:
        what = [f"{n}: alignment failed" for n in failed] + [f"{f['stream']}: {f['check']}" for f in health] + converted
        return "flagged", "; ".join(what)
    name, dev = next(iter(devices.items()))
    base = baseline.get(name)
    total = dev["total_rmse_deg"]
    if base is not None and abs(total - base) > 0.05:
        return "SILENT", f"{total:.3f} deg against {base:.3f}, nothing reported"
    return "accepted", f"{total:.3f} deg"


if __name__ == "__main__":
    main()
