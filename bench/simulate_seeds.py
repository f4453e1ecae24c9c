"""Every built-in trial simulates for every seed (issue 14): the virtual lab run for N seeds per trial.

    python bench/simulate_seeds.py --seeds 1000 [--workers 2]

Runs ``imubench.sim.simulate`` (motion, MuJoCo playback, every device) for seeds 0..N-1 of each
built-in trial, counts failures (with the first error of each trial), and the swing rate scale
(``imubench.sim.motion``: > 1 where the drawn swings had to be sped up to fit the active time).
Writes bench/results/simulate_seeds.md.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from provenance import write_result

RESULTS = Path(__file__).parent / "results" / "simulate_seeds.md"


def run(job: tuple[str, int]) -> tuple[str, int, str | None, list[float]]:
    from imubench.sim import load_trial, simulate
    from imubench.sim.motion import Swings, plan_swings
    from imubench.sim.simulate import rng_for

    name, seed = job
    trial = load_trial(name)
    scales = []
    if trial.profiles and all(isinstance(p, Swings) for p in trial.profiles.values()):
        rng = rng_for(seed, "motion")
        scales = [plan_swings(trial.profiles[j], *trial.active_s, rng).rate_scale for j in ("yaw", "pitch", "roll") if j in trial.profiles]
    try:
        simulate(trial, seed)
    except Exception as err:  # noqa: BLE001 - every failure is counted and reported
        return name, seed, f"{type(err).__name__}: {err}", scales
    return name, seed, None, scales


def main() -> None:
    from imubench.sim import builtin_trials

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    trials = builtin_trials()
    jobs = [(t, s) for s in range(args.seeds) for t in trials]  # seed by seed: an interrupted run has covered every trial alike
    start = time.perf_counter()
    failures: dict[str, list[tuple[int, str]]] = {t: [] for t in trials}
    scales: dict[str, list[float]] = {t: [] for t in trials}
    done = {t: 0 for t in trials}
    with ProcessPoolExecutor(args.workers) as pool:
        for k, (name, seed, error, sc) in enumerate(pool.map(run, jobs, chunksize=len(trials)), start=1):
            if error:
                failures[name].append((seed, error))
            scales[name] += sc
            done[name] += 1
            if k % (50 * len(trials)) == 0 or k == len(jobs):
                report(args, trials, done, failures, scales, time.perf_counter() - start, complete=k == len(jobs))


def report(args, trials, done, failures, scales, wall, *, complete) -> None:
    n = min(done.values())
    lines = [f"# Every built-in trial, {n} seeds" + ("" if complete else f" (of {args.seeds}: interrupted or still running)"), "",
             f"`python bench/simulate_seeds.py --seeds {args.seeds} --workers {args.workers}`: {wall:.0f} s on this machine.", "",
             "| trial | seeds | failed | first failure | swing rate scale > 1 | scale max |", "| --- | --- | --- | --- | --- | --- |"]
    for t in trials:
        s = np.array(scales[t])
        first = f"seed {failures[t][0][0]}: {failures[t][0][1]}" if failures[t] else ""
        lines.append(f"| {t} | {done[t]} | {len(failures[t])} | {first} | "
                     + (f"{(s > 1).mean():.1%} | {s.max():.3f} |" if len(s) else "- | - |"))
    text = "\n".join(lines) + "\n"
    write_result(RESULTS, text)
    print(text)


if __name__ == "__main__":
    main()
