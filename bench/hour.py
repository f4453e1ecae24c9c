"""An hour-long recording through the command line: wall time and peak memory of each step (issue 15).

    python bench/hour.py [--work DIR] [--duration-s 3600] [--wb3-rate 200] [--keep]

Writes its trial TOML (trial B's free 3-D rotations, ``--duration-s`` long, Vicon at 200 Hz, the
WB-3 at 200 Hz as a CAN log), then runs, each in its own process under ``/usr/bin/time -v`` (wall
clock and the main process's maximum resident set size), sampling the summed proportional set size
of the step's processes (``simulate`` forks one to write the Vicon CSV):

1. ``imubench simulate hour.toml --out DIR/sim``
2. ``imubench estimate DIR/sim/wb3.can.csv --filter wb3 --out DIR/wb3.csv``
3. ``imubench score DIR/sim --filter wb3 --method fast --json DIR/score.json``

and reports the fast method's own ``runtime_s`` per device and the score's stages (``provenance.timing_s``) from
the score. The goals: simulate
<= 20 s and <= 1 GB, estimate <= 5 s and <= 0.5 GB, score <= 10 s and <= 1 GB; the fast method
<= 2 s per device. ``--wb3-rate 1000`` is the issue's 1 kHz variant: the WB-3 at 1 kHz, which its
CAN protocol cannot carry, so the simulator writes it as a raw IMU CSV (``wb3.imu.csv``) and the
estimate reads that; its bound is 1.5 GB for every step. Writes bench/results/hour.md
(``--duration-s`` other than 3600: hour_<s>.md; ``--wb3-rate``: ..._wb3_<rate>hz.md).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from importlib.resources import files
from pathlib import Path

from provenance import write_result


def trial_toml(duration_s: float, wb3_rate_hz: float = 200.0) -> str:
    """Trial B's definition (free 3-D rotations) made ``duration_s`` long, with the Vicon at 200 Hz and the
    WB-3 at ``wb3_rate_hz``."""
    text = (files("imubench.sim_models") / "trials" / "B.toml").read_text()
    text = "# bench/hour.py: trial B made longer\n" + re.sub(r"(?m)^#.*\n", "", text)  # B's own comments describe 50 s at 100 Hz
    text, n_description = re.subn(r"(?m)^description = .*$", f'description = "free 3-D rotations, {duration_s:g} s, Vicon 200 Hz '
                                  '(bench/hour.py, from trial B)"', text)
    text, n_duration = re.subn(r"(?m)^duration_s = .*$", f"duration_s = {duration_s:.1f}", text)
    text, n_rate = re.subn(r"(?m)^(\[vicon\]\s*\nrate_hz = ).*$", r"\g<1>200.0", text)
    if (n_description, n_duration, n_rate) != (1, 1, 1) or "[wb3]" in text:
        sys.exit("trial B's TOML no longer has one description, duration_s and [vicon] rate_hz line each (and no [wb3]): "
                 "update bench/hour.py")
    return text + ("" if wb3_rate_hz == 200.0 else f"\n[wb3]\nrate_hz = {wb3_rate_hz:.1f}\n")


GOALS = {"simulate": (20.0, 1000.0), "estimate": (5.0, 500.0), "score": (10.0, 1000.0)}
GOAL_1KHZ_MB = 1500.0


def _tree(pid: int) -> list[int]:
    out = [pid]
    try:
        for child in Path(f"/proc/{pid}/task/{pid}/children").read_text().split():
            out += _tree(int(child))
    except OSError:
        pass
    return out


def _pss_kb(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
            if line.startswith("Pss:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def timed(cmd: list[str], cwd: Path) -> tuple[float, float, float]:
    """Wall seconds and peak resident MB of ``cmd`` (``/usr/bin/time -v``: the main process), and the peak of the
    summed proportional set size of it and every process it starts (sampled every 50 ms; pages two processes
    share count half to each), MB."""
    proc = subprocess.Popen(["/usr/bin/time", "-v", *cmd], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    peak = 0
    while proc.poll() is None:
        peak = max(peak, sum(_pss_kb(p) for p in _tree(proc.pid)[1:]))  # without /usr/bin/time itself
        time.sleep(0.05)
    _, err = proc.communicate()
    if proc.returncode not in (0, 3):
        sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{err[-2000:]}")
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([\d.]+)", err)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", err)
    h, m, s = (float(g) if g else 0.0 for g in wall.groups())
    return h * 3600 + m * 60 + s, int(rss.group(1)) / 1024, peak / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, help="where the recording goes (default: a temporary folder, removed)")
    ap.add_argument("--duration-s", type=float, default=3600.0)
    ap.add_argument("--wb3-rate", type=float, default=200.0, help="the WB-3's rate, Hz (1000: the issue's 1 kHz variant)")
    ap.add_argument("--keep", action="store_true", help="keep the work folder")
    args = ap.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="imubench-hour-"))
    work.mkdir(parents=True, exist_ok=True)
    (work / "hour.toml").write_text(trial_toml(args.duration_s, args.wb3_rate))
    raw = "sim/wb3.can.csv" if args.wb3_rate == 200.0 else "sim/wb3.imu.csv"
    exe = [sys.executable, "-m", "imubench.cli.main", "-q"]
    steps = {
        "simulate": [*exe, "simulate", "hour.toml", "--out", "sim", "--force"],
        "estimate": [*exe, "estimate", raw, "--filter", "wb3", "--out", "wb3.csv", "--force"],
        "score": [*exe, "score", "sim", "--filter", "wb3", "--method", "fast", "--json", "score.json", "--force"],
    }
    rows = []
    try:
        for name, cmd in steps.items():
            wall, rss, pss = timed(cmd, work)
            goal_s, goal_mb = GOALS[name]
            if args.wb3_rate != 200.0:
                goal_s, goal_mb = float("nan"), GOAL_1KHZ_MB
            goal = f"<= {goal_mb:g} MB" if goal_s != goal_s else f"<= {goal_s:g} s, <= {goal_mb:g} MB"
            rows.append(f"| `imubench {' '.join(cmd[len(exe):])}` | {wall:.1f} | {rss:.0f} | {pss:.0f} | {goal} |")
            print(rows[-1], flush=True)
        doc = json.loads((work / "score.json").read_text())
        fits = [f"{d}: {v['alignment']['runtime_s']:.2f} s ({'within' if v['alignment']['runtime_s'] <= 2.0 else 'over'} the goal; "
                f"alignment {v['status']})" for d, v in doc["devices"].items()]
        sizes = {p.name: p.stat().st_size / 1e6 for p in (work / "sim").iterdir()}
        timing = doc["provenance"].get("timing_s") or {}
    finally:
        if not args.keep and args.work is None:
            shutil.rmtree(work, ignore_errors=True)
    wb3 = "WB-3 200 Hz CAN log" if args.wb3_rate == 200.0 else f"WB-3 {args.wb3_rate:g} Hz raw IMU CSV"
    rate_arg = "" if args.wb3_rate == 200.0 else f" --wb3-rate {args.wb3_rate:g}"
    text = "\n".join([
        f"# A {args.duration_s:g} s recording (Vicon 200 Hz, {wb3}, InertiaCube3)", "",
        f"`python bench/hour.py --duration-s {args.duration_s:g}{rate_arg}`: each step in its own process, `/usr/bin/time -v`.", "",
        "| step | wall s | peak MB (main process, RSS) | peak MB (all its processes, summed PSS) | goal |",
        "| --- | --- | --- | --- | --- |", *rows, "",
        "RSS is what `/usr/bin/time -v` reports for the main process. `simulate` writes a long trial's Vicon CSV in a forked "
        "process; the summed PSS (sampled every 50 ms, pages the processes share counted once) is the memory of both.", "",
        f"The fast method's own time per device (score.json `runtime_s`): {'; '.join(fits)} (goal <= 2 s).", "",
        "Where the score's time goes (score.json `provenance.timing_s`, seconds; the rest of the process is start-up, the "
        "terminal and writing the JSON):", "", "| stage | s |", "| --- | --- |",
        *(f"| {k} | {v:.2f} |" for k, v in timing.items()), f"| sum | {sum(timing.values()):.2f} |", "",
        "Files: " + ", ".join(f"{k} {v:.0f} MB" for k, v in sorted(sizes.items())) + ".", ""])
    stem = "hour" if args.duration_s == 3600 else f"hour_{args.duration_s:g}"
    out = Path(__file__).parent / "results" / (f"{stem}.md" if args.wb3_rate == 200.0 else f"{stem}_wb3_{args.wb3_rate:g}hz.md")
    write_result(out, text)
    print(text)


if __name__ == "__main__":
    main()
