"""An hour-long recording through the command line: wall time and peak memory of each step (issue 15).

    python bench/hour.py [--work DIR] [--duration-s 3600] [--keep]

Writes its trial TOML (trial B's free 3-D rotations, ``--duration-s`` long, Vicon at 200 Hz, the
WB-3 at 200 Hz as a CAN log), then runs, each in its own process under ``/usr/bin/time -v`` (wall
clock and maximum resident set size):

1. ``imubench simulate hour.toml --out DIR/sim``
2. ``imubench estimate DIR/sim/wb3.can.csv --filter wb3 --out DIR/wb3.csv``
3. ``imubench score DIR/sim --filter wb3 --method fast --json DIR/score.json``

and reports the fast method's own ``runtime_s`` per device from the score. The goals: simulate
<= 20 s and <= 1 GB, estimate <= 5 s and <= 0.5 GB, score <= 10 s and <= 1 GB; the fast method
<= 2 s per device. Writes bench/results/hour.md (``--duration-s`` other than 3600: hour_<s>.md).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from importlib.resources import files
from pathlib import Path


def trial_toml(duration_s: float) -> str:
    """Trial B's definition (free 3-D rotations) made ``duration_s`` long, with the Vicon at 200 Hz."""
    text = (files("imubench.sim_models") / "trials" / "B.toml").read_text()
    text = "# bench/hour.py: trial B made longer\n" + re.sub(r"(?m)^#.*\n", "", text)  # B's own comments describe 50 s at 100 Hz
    text, n_description = re.subn(r"(?m)^description = .*$", f'description = "free 3-D rotations, {duration_s:g} s, Vicon 200 Hz '
                                  '(bench/hour.py, from trial B)"', text)
    text, n_duration = re.subn(r"(?m)^duration_s = .*$", f"duration_s = {duration_s:.1f}", text)
    text, n_rate = re.subn(r"(?m)^(\[vicon\]\s*\nrate_hz = ).*$", r"\g<1>200.0", text)
    if (n_description, n_duration, n_rate) != (1, 1, 1):
        sys.exit("trial B's TOML no longer has one description, duration_s and [vicon] rate_hz line each: update bench/hour.py")
    return text


GOALS = {"simulate": (20.0, 1000.0), "estimate": (5.0, 500.0), "score": (10.0, 1000.0)}


def timed(cmd: list[str], cwd: Path) -> tuple[float, float]:
    """Wall seconds and peak resident MB of ``cmd`` (``/usr/bin/time -v``)."""
    out = subprocess.run(["/usr/bin/time", "-v", *cmd], cwd=cwd, capture_output=True, text=True, check=False)
    if out.returncode not in (0, 3):
        sys.exit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([\d.]+)", out.stderr)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", out.stderr)
    h, m, s = (float(g) if g else 0.0 for g in wall.groups())
    return h * 3600 + m * 60 + s, int(rss.group(1)) / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, help="where the recording goes (default: a temporary folder, removed)")
    ap.add_argument("--duration-s", type=float, default=3600.0)
    ap.add_argument("--keep", action="store_true", help="keep the work folder")
    args = ap.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="imubench-hour-"))
    work.mkdir(parents=True, exist_ok=True)
    (work / "hour.toml").write_text(trial_toml(args.duration_s))
    exe = [sys.executable, "-m", "imubench.cli.main", "-q"]
    steps = {
        "simulate": [*exe, "simulate", "hour.toml", "--out", "sim", "--force"],
        "estimate": [*exe, "estimate", "sim/wb3.can.csv", "--filter", "wb3", "--out", "wb3.csv", "--force"],
        "score": [*exe, "score", "sim", "--filter", "wb3", "--method", "fast", "--json", "score.json", "--force"],
    }
    rows = []
    try:
        for name, cmd in steps.items():
            wall, rss = timed(cmd, work)
            goal_s, goal_mb = GOALS[name]
            rows.append(f"| `imubench {' '.join(cmd[len(exe):])}` | {wall:.1f} | {rss:.0f} | <= {goal_s:g} s, <= {goal_mb:g} MB |")
            print(rows[-1], flush=True)
        doc = json.loads((work / "score.json").read_text())
        fits = [f"{d}: {v['alignment']['runtime_s']:.2f} s ({v['status']})" for d, v in doc["devices"].items()]
        sizes = {p.name: p.stat().st_size / 1e6 for p in (work / "sim").iterdir()}
    finally:
        if not args.keep and args.work is None:
            shutil.rmtree(work, ignore_errors=True)
    text = "\n".join([
        f"# A {args.duration_s:g} s recording (Vicon 200 Hz, WB-3 200 Hz CAN log, InertiaCube3)", "",
        f"`python bench/hour.py --duration-s {args.duration_s:g}`: each step in its own process, `/usr/bin/time -v`.", "",
        "| step | wall s | peak MB | goal |", "| --- | --- | --- | --- |", *rows, "",
        f"The fast method's own time per device (score.json `runtime_s`): {'; '.join(fits)} (goal <= 2 s).", "",
        "Files: " + ", ".join(f"{k} {v:.0f} MB" for k, v in sorted(sizes.items())) + ".", ""])
    out = Path(__file__).parent / "results" / ("hour.md" if args.duration_s == 3600 else f"hour_{args.duration_s:g}.md")
    out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
