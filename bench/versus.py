"""The user's commands timed against an earlier commit, in one run: each ratio as issue 26 judges it.

    python bench/versus.py [--base 6e1bdee] [--duration-s 600] [--repeat 3] [--work DIR]

Installs ``--base`` into an environment of its own (a git worktree of this repository and a venv
beside it, under ``--work``; kept and reused), then runs each command as a whole process with the
base and with this checkout, interleaved (base, this, base, this, ...), ``--repeat`` times, and
reports the best wall time of each and their ratio (base / this: above 1 is faster today):

1. ``imubench simulate`` of a ``--duration-s`` free-rotation trial (bench/hour.py's trial: Vicon
   200 Hz, the WB-3 as a CAN log, the InertiaCube3);
2. ``imubench estimate`` of its WB-3 log with the WB-3 EKF;
3. ``imubench score DIR --filter wb3 --method fast`` on it;
4. ``imubench score`` of BROAD 02's attitudes with ``--method fast`` (a 3-minute 286 Hz recording;
   the WB-3 EKF's attitude written once by this checkout's ``estimate``);
5. ``imubench score`` of trial A as simulated with ``--filter wb3 --only wb3 --method ga-dtw`` (the WB-3
   EKF's attitudes: the whole process, and the GA's own ``runtime_s``);
6. the first ``imubench estimate --filter wb3`` of trial A's CAN log after installing, and the second (once
   each): numba's caches are removed and each version installed again into its venv (``pip install -e``, its own
   build backend: this checkout's compiles the WB-3 kernel at install, the base's does not), the install's own
   time reported beside.

Each version simulates into a folder of its own; the folders' files are compared byte for byte
(``truth.json`` and the JSON results carry run times and versions, so only the data files are).
Writes bench/results/versus_<base>_<duration>s.md.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import time
from pathlib import Path

from hour import trial_toml
from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
BROAD02 = REPO / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"


def base_env(commit: str, work: Path) -> Path:
    """The ``imubench`` executable of ``commit``, installed (once) in a venv under ``work``."""
    tree, venv = work / f"tree-{commit}", work / f"venv-{commit}"
    exe = venv / "bin" / "imubench"
    if exe.exists():
        return exe
    if not tree.exists():
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), commit], check=True, capture_output=True)
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "-e", str(tree)], check=True)
    return exe


def timed(argv: list[str]) -> float:
    start = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if done.returncode not in (0, 3):  # 3: scored, with a failed alignment (said in its table)
        sys.exit(f"{' '.join(argv)} exited {done.returncode}:\n{done.stderr[-2000:]}")
    return seconds


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())
            if p.is_file() and p.suffix not in (".json",)}


def run(base: Path, head: Path, work: Path, duration_s: float, repeat: int, base_tree: Path) -> tuple[list[tuple[str, float, float]], list[str]]:
    (work / "trial.toml").write_text(trial_toml(duration_s))
    exes = {"base": base, "this": head}
    rows: list[tuple[str, float, float]] = []

    def both(label: str, argv_of) -> None:
        best = {"base": float("inf"), "this": float("inf")}
        for k in range(repeat):
            for name, exe in exes.items():
                best[name] = min(best[name], timed(argv_of(name, exe, k)))
        rows.append((label, best["base"], best["this"]))
        print(f"{label}: base {best['base']:.2f} s, this {best['this']:.2f} s", flush=True)

    both(f"simulate ({duration_s:g} s trial)", lambda n, exe, k: [str(exe), "-q", "simulate", str(work / "trial.toml"), "--out",
                                                                  str(work / f"sim-{n}"), "--seed", "0", "--force"])
    same = digests(work / "sim-base") == digests(work / "sim-this")
    notes = [f"The simulated folders' data files are {'byte for byte the same' if same else 'NOT the same'} with both versions."]
    both("estimate --filter wb3 (its CAN log)", lambda n, exe, k: [str(exe), "-q", "estimate", str(work / f"sim-{n}" / "wb3.can.csv"),
                                                                   "--filter", "wb3", "--out", str(work / f"wb3-{n}.csv"), "--force"])
    same = (work / "wb3-base.csv").read_bytes() == (work / "wb3-this.csv").read_bytes()
    notes.append(f"The estimates are {'byte for byte the same' if same else 'NOT the same'}.")
    both("score DIR --filter wb3 --method fast", lambda n, exe, k: [str(exe), "-q", "score", str(work / f"sim-{n}"), "--filter", "wb3",
                                                                    "--method", "fast", "--json", str(work / f"score-{n}.json"), "--force"])
    scores = [json.loads((work / f"score-{n}.json").read_text())["devices"] for n in exes]
    same = all(scores[0][d]["total_rmse_deg"] == scores[1][d]["total_rmse_deg"] for d in scores[0])
    notes.append(f"The scores' total RMSE is {'the same' if same else 'NOT the same'} to the last bit with both versions.")
    attitude = work / "broad02_wb3_q.csv"
    if not attitude.exists():  # the attitude alone: an older version reads no stated covariance (cov_* columns)
        full = work / "broad02_wb3.csv"
        if not full.exists():
            subprocess.run([str(head), "-q", "estimate", f"{BROAD02}#imu", "--filter", "wb3", "--out", str(full)], check=True)
        lines = full.read_text().splitlines()
        attitude.write_text("\n".join(line if line.startswith("#") else ",".join(line.split(",")[:5]) for line in lines) + "\n")
    both("score BROAD 02 (286 Hz, 3 min) attitudes --method fast", lambda n, exe, k: [
        str(exe), "-q", "score", "--reference", f"{BROAD02}#optical", "--device", f"wb3={attitude}", "--method", "fast"])
    sim_a = work / "A"
    if not sim_a.exists():
        subprocess.run([str(head), "-q", "simulate", "A", "--out", str(sim_a), "--seed", "0"], check=True)
    whole = {name: float("inf") for name in exes}
    runtime = {name: float("inf") for name in exes}
    for k in range(repeat):  # the WB-3's GA+DTW (its EKF's attitudes), interleaved like the rest
        for name, exe in exes.items():
            out = work / f"ga-{name}.json"
            whole[name] = min(whole[name], timed([str(exe), "-q", "score", str(sim_a), "--filter", "wb3", "--only", "wb3", "--method", "ga-dtw",
                                                  "--json", str(out), "--force"]))
            runtime[name] = min(runtime[name], json.loads(out.read_text())["devices"]["wb3"]["alignment"]["runtime_s"])
    rows.append(("score trial A --filter wb3 --only wb3 --method ga-dtw, whole process", whole["base"], whole["this"]))
    rows.append(("  its GA+DTW runtime_s", runtime["base"], runtime["this"]))
    # the first WB-3 estimate after installing (each version's install step run again on a tree without numba's caches)
    # and the second (from numba's cache)
    trees = {"base": base_tree, "this": REPO}
    first, second, install = {}, {}, {}
    for name, exe in exes.items():
        for cached in [*(trees[name] / "src").rglob("*.nbi"), *(trees[name] / "src").rglob("*.nbc")]:
            cached.unlink()
        start = time.perf_counter()
        subprocess.run([str(exe.parent / "pip"), "install", "-q", "--no-deps", "-e", str(trees[name])], check=True, capture_output=True)
        install[name] = time.perf_counter() - start
        argv = [str(exe), "-q", "estimate", str(sim_a / "wb3.can.csv"), "--filter", "wb3", "--out", str(work / f"first-{name}.csv"), "--force"]
        first[name], second[name] = timed(argv), timed(argv)
    rows.append(("`pip install --no-deps -e` (the install step, numba's caches removed)", install["base"], install["this"]))
    rows.append(("first WB-3 estimate of trial A after installing", first["base"], first["this"]))
    rows.append(("  the second (numba's cache)", second["base"], second["this"]))
    notes.append(f"The first WB-3 estimate after installing takes {first['this'] / second['this']:.1f}x the second with this checkout "
                 f"({first['base'] / second['base']:.1f}x with the base; issue 26's goal: 1.3x).")
    return rows, notes


def markdown(base: str, duration_s: float, repeat: int, rows, notes, seconds: float) -> str:
    lines = [f"# This checkout against {base}: the user's commands, in one run", "",
             f"`python bench/versus.py --base {base} --duration-s {duration_s:g} --repeat {repeat}` ({seconds:.0f} s). Whole processes, "
             f"interleaved, best of {repeat}; seconds; ratio = base / this (above 1: faster today).", "",
             "| command | base | this | ratio |", "| --- | --- | --- | --- |"]
    lines += [f"| {label} | {b:.2f} | {t:.2f} | {b / t:.2f}x |" for label, b, t in rows]
    return "\n".join(lines + ["", *notes]) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="6e1bdee")
    parser.add_argument("--duration-s", type=float, default=600.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--work", type=Path, default=Path("/tmp/imubench-versus"))
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    base = base_env(args.base, args.work)
    head = Path(sys.executable).parent / "imubench"
    rows, notes = run(base, head, args.work, args.duration_s, args.repeat, args.work / f"tree-{args.base}")
    text = markdown(args.base, args.duration_s, args.repeat, rows, notes, time.perf_counter() - t0)
    write_result(args.out / f"versus_{args.base}_{args.duration_s:g}s.md", text)
    print(text)


if __name__ == "__main__":
    main()
