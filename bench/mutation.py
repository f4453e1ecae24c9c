"""Mutation testing of the modules whose numbers users read, in slices that fit 2 cores (issue 39).

    python bench/mutation.py --list
    python bench/mutation.py --slice health --slice metrics
    python bench/mutation.py --slice all        # every slice: hours on 2 cores

Each slice mutates its modules with mutmut (the project's ``[tool.mutmut]`` in pyproject.toml) and runs only the
tests meant for them. It runs in a fresh clone of the commit checked out (so no ``mutants/`` folder lands in the
working tree, and what is tested is what is committed), then writes ``bench/results/mutation.md``: per slice and
module, the mutants killed, survived, not reached (``no tests``: mutmut's tracing saw no test run the function,
e.g. one that runs only when the module is imported) and equivalent. A mutant is equivalent only where
``mutation_equivalent.toml`` names it with its reason. The score is killed over the non-equivalent mutants.
Slices not run this time keep their last rows (each row says at which commit it ran).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from provenance import write_result

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "bench" / "results" / "mutation.md"
STATE = REPO / "bench" / "results" / "mutation.json"
EQUIVALENT = REPO / "mutation_equivalent.toml"

#: slice -> (the modules it mutates, the tests meant for them)
SLICES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "health": (("src/imubench/health/*",), ("tests/test_health_checks.py", "tests/test_robustness.py")),
    "metrics": (("src/imubench/measures/metrics.py",), ("tests/test_metrics.py", "tests/test_over_time.py", "tests/test_compare.py")),
    "over_time": (("src/imubench/measures/over_time.py",), ("tests/test_over_time.py",)),
    "compare": (("src/imubench/report/compare.py",), ("tests/test_compare.py",)),
    "core": (("src/imubench/core/*",), ("tests/test_core_units.py", "tests/test_rotations.py", "tests/test_resample.py",
                                         "tests/test_series.py", "tests/test_filters.py", "tests/test_markers.py",
                                         "tests/test_estimator_frames.py", "tests/test_metrics.py")),
    "score": (("src/imubench/pipeline/score.py", "src/imubench/pipeline/score_sigma.py"),
              ("tests/test_evaluate.py", "tests/test_score_sigma.py", "tests/test_score_folder.py")),
    "sync_fast": (("src/imubench/sync/fast.py", "src/imubench/sync/clock.py", "src/imubench/sync/alignment.py"),
                  ("tests/test_sync_fast.py",)),
    "sync_physics": (("src/imubench/sync/physics/*", "src/imubench/sync/rig.py", "src/imubench/sync/calibrate.py"),
                     ("tests/test_sync_physics.py", "tests/test_score_sigma.py")),
    # the readers' numeric parsing (issue 39): the formats' own readers and the WB-3's counts to SI units; not the file plumbing
    # (files.py, manifest.py, parallel.py) nor the writers
    "io": (tuple(f"src/imubench/io/{m}.py" for m in ("tables", "vicon_csv", "imu_csv", "attitude_csv", "ic3_log", "broad", "tum",
                                                      "euroc", "c3d", "wb3_protocol", "can_log")),
           ("tests/test_io_contract.py", "tests/test_io_corruption.py", "tests/test_mag_units.py", "tests/test_epoch_clocks.py",
            "tests/test_wb3_protocol.py", "tests/test_wb3_can.py", "tests/test_formats_ros.py")),  # the last: EuRoC's and TUM's
}
STATUSES = ("killed", "survived", "no tests", "timeout", "suspicious", "segfault", "skipped", "not checked")


def equivalent() -> dict[str, str]:
    """Mutant name -> why it is equivalent (``mutation_equivalent.toml``'s ``[equivalent]`` table)."""
    if not EQUIVALENT.exists():
        return {}
    return dict(tomllib.loads(EQUIVALENT.read_text())["equivalent"])


def module_of(mutant: str) -> str:
    """``imubench.health.checks.x__repeated__mutmut_3`` -> ``imubench.health.checks``."""
    return re.split(r"\.x[_ǁ]", mutant, maxsplit=1)[0]


def run_slice(name: str, children: int, budget_s: float | None = None) -> tuple[dict[str, dict[str, int]], list[str], str]:
    """One slice in a fresh clone of HEAD: per module, the count of each status (and ``equivalent``); the mutants not
    killed, ``NAME: status`` (what a test is missing, or what ``mutation_equivalent.toml`` should explain); the commit.
    With ``budget_s``, mutmut is stopped after that long and what it checked is counted (``not checked`` for the rest)."""
    modules, tests = SLICES[name]
    with tempfile.TemporaryDirectory(prefix=f"mutation-{name}-") as tmp:
        work = Path(tmp) / "repo"
        subprocess.run(["git", "clone", "-q", str(REPO), str(work)], check=True)
        pyproject = work / "pyproject.toml"
        text = pyproject.read_text()
        text += "only_mutate = " + json.dumps(list(modules)) + "\n"
        # a test that runs a Dask batch is left out: its worker processes import the mutated code outside mutmut's
        # runner, which then cannot find its configuration (the batch's own tests run in the default suite)
        text += "pytest_add_cli_args_test_selection = " + json.dumps([*tests, "-k", "not batch"]) + "\n"
        pyproject.write_text(text)
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba")}
        proc = subprocess.Popen([_mutmut(), "run", "--max-children", str(children)], cwd=work, env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            proc.wait(timeout=budget_s)
        except subprocess.TimeoutExpired:  # the budget spent: stop mutmut and its children, count what it checked
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait()
        else:
            if proc.returncode:
                raise subprocess.CalledProcessError(proc.returncode, "mutmut run")
        return collect(work, env)


def _mutmut() -> str:
    return shutil.which("mutmut", path=str(Path(sys.executable).parent)) or "mutmut"


def collect(work: Path, env: dict[str, str] | None = None) -> tuple[dict[str, dict[str, int]], list[str], str]:
    """What mutmut found in its work tree ``work`` (a run finished or stopped: a mutant it did not reach is
    ``not checked``): per module the count of each status, the mutants not killed, the tree's commit."""
    equiv = equivalent()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=work, capture_output=True, text=True, check=True).stdout.strip()
    listing = subprocess.run([_mutmut(), "results", "--all", "true"], cwd=work, env=env or dict(os.environ), check=True,
                             capture_output=True, text=True).stdout
    out: dict[str, dict[str, int]] = {}
    alive: list[str] = []
    for line in listing.splitlines():
        if ":" not in line:
            continue
        mutant, status = (x.strip() for x in line.rsplit(":", 1))
        counts = out.setdefault(module_of(mutant), {s: 0 for s in (*STATUSES, "equivalent")})
        if mutant in equiv and status != "killed":
            counts["equivalent"] += 1
        elif status in counts:
            counts[status] += 1
        if status not in ("killed", "timeout", "not checked") and mutant not in equiv:
            alive.append(f"{mutant}: {status}")
    return out, alive, commit


def score(counts: dict[str, int]) -> tuple[int, int]:
    """(killed, non-equivalent mutants): a timeout counts as killed (the mutant hung the tests)."""
    total = sum(v for k, v in counts.items() if k not in ("equivalent", "skipped", "not checked"))
    return counts["killed"] + counts["timeout"], total


def markdown(state: dict) -> str:
    lines = ["# Mutation testing", "",
             "`python bench/mutation.py --slice NAME` (mutmut, the project's `[tool.mutmut]`; each slice its modules and the tests "
             "meant for them, in a fresh clone). Killed over the non-equivalent mutants (a timeout counts as killed); `no tests`: "
             "mutmut's tracing saw no test run the function (one that runs only at import, or untested), counted as not killed; "
             "equivalent ones are named with their reason in `mutation_equivalent.toml`. Goal: at least 85 % killed in every module.", "",
             "| slice | module | killed | survived | no tests | equivalent | score | run at |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    everything = {s: 0 for s in (*STATUSES, "equivalent")}
    for name in SLICES:
        if name not in state:
            lines.append(f"| {name} | {', '.join(SLICES[name][0])} | - | - | - | - | not run | - |")
            continue
        run = state[name]
        for module, counts in sorted(run["modules"].items()):
            killed, total = score(counts)
            for k, v in counts.items():
                everything[k] += v
            unchecked = counts.get("not checked", 0)
            partial = f" (partial: {unchecked} of {total + unchecked + counts['equivalent']} not reached in the time given)" if unchecked else ""
            lines.append(f"| {name} | `{module}` | {killed} | {counts['survived']} | {counts['no tests']} | {counts['equivalent']} | "
                         f"{killed / total:.0%}{partial} | {run['commit']}, {run['seconds']:.0f} s |" if total else
                         f"| {name} | `{module}` | 0 | 0 | 0 | {counts['equivalent']} | not reached ({counts.get('not checked', 0)} "
                         f"mutants) | {run['commit']} |")
    killed, total = score(everything)
    if total:
        lines += ["", f"Over the slices run: {killed} of {total} non-equivalent mutants killed ({killed / total:.1%}); "
                      f"{everything['survived']} survived, {everything['no tests']} not reached, {everything['equivalent']} equivalent."]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--slice", action="append", default=[], help="a slice to run (--list shows them; 'all' for every one)")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--children", type=int, default=os.cpu_count() or 2, help="mutmut's parallel test runs")
    ap.add_argument("--render", action="store_true", help="write mutation.md again from mutation.json (the slices run so far)")
    ap.add_argument("--budget", type=float, metavar="SECONDS",
                    help="stop each slice's mutmut after this long and count what it checked (the rest: not checked)")
    ap.add_argument("--collect", type=Path, metavar="DIR",
                    help="count what a stopped run's mutmut work tree DIR checked, as the one --slice's result (SECONDS: --budget)")
    args = ap.parse_args()
    if args.collect:
        if len(args.slice) != 1 or args.slice[0] not in SLICES:
            raise SystemExit("--collect DIR needs the one --slice it ran")
        state = json.loads(STATE.read_text()) if STATE.exists() else {}
        modules, alive, commit = collect(args.collect)
        sys.argv = [a if a != str(args.collect) else "DIR" for a in sys.argv]  # the footer's command: no machine's temporary path
        state[args.slice[0]] = {"commit": commit, "seconds": args.budget or float("nan"), "modules": modules, "not_killed": alive}
        STATE.write_text(json.dumps(state, indent=1, sort_keys=True) + "\n")
        write_result(RESULTS, markdown(state))
        return
    if args.render:
        write_result(RESULTS, markdown(json.loads(STATE.read_text())))
        return
    if args.list or not args.slice:
        for name, (modules, tests) in SLICES.items():
            print(f"{name}: {', '.join(modules)}  <-  {', '.join(tests)}")
        return
    names = list(SLICES) if "all" in args.slice else args.slice
    unknown = [n for n in names if n not in SLICES]
    if unknown:
        raise SystemExit(f"unknown slice(s) {unknown}: expected some of {list(SLICES)}")
    state = json.loads(STATE.read_text()) if STATE.exists() else {}
    for name in names:
        start = time.perf_counter()
        modules, alive, commit = run_slice(name, args.children, args.budget)
        state = json.loads(STATE.read_text()) if STATE.exists() else {}  # read again: another slice may have ended meanwhile
        state[name] = {"commit": commit, "seconds": time.perf_counter() - start, "modules": modules, "not_killed": alive}
        STATE.write_text(json.dumps(state, indent=1, sort_keys=True) + "\n")
        write_result(RESULTS, markdown(state))  # after each slice: a long run stopped keeps what it measured
        print(name, {m: score(c) for m, c in modules.items()}, flush=True)


if __name__ == "__main__":
    main()
