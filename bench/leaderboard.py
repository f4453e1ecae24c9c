"""A leaderboard of the attitude filters on the shipped BROAD trials: as BROAD evaluates them, absolute and fitted (issue 40).

Run: python bench/leaderboard.py [--out bench/results]

Every filter imubench runs on a raw IMU (VQF 6D and 9D, Madgwick, Mahony, imufusion, the WB-3 EKF) on every trial in
data/broad, over BROAD's ``movement`` mask, three ways: ``none`` (the dataset's own alignment: BROAD's evaluation, "as
given"), ``rig`` (absolute: a rig calibrated on trial 02, and on 07 for trial 02 itself; nothing fitted to the filter's
output) and ``fast`` (fitted: q_world, q_body and the clock fitted to the filter's output, which absorbs its mean
error). One batch (:func:`imubench.experiments.batch.run_jobs`), then ``imubench compare``'s aggregate
(:func:`imubench.report.aggregate.aggregate`) per kind and component: each filter's mean total, heading and inclination
RMSE over the trials, BROAD's group means, its rank on the trials every filter scored, and its test against the first
(a t interval over the trials). A failed alignment is counted, not scored. Writes leaderboard.md and .json.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from provenance import write_result

from imubench.experiments.batch import Job, run_jobs
from imubench.io.results import write_json
from imubench.pipeline import BROAD_GROUPS, load_session
from imubench.pipeline.evaluation import calibrate
from imubench.report.aggregate import aggregate
from imubench.report.compare import KINDS, load_runs

REPO = Path(__file__).resolve().parents[1]
FILTERS = ("vqf6d", "vqf9d", "madgwick", "mahony", "imufusion", "wb3")
METHODS = ("none", "rig", "fast")
COMPONENTS = ("total", "heading", "inclination")


def run(work: Path) -> dict:
    trials = sorted((REPO / "data" / "broad").glob("*.hdf5"))
    rigs = {}
    for key in ("02", "07"):
        path = next(t for t in trials if t.name.startswith(key))
        session = load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True)
        rigs[key] = work / f"rig_{key}.json"
        write_json(calibrate(session).as_dict(), rigs[key])
    jobs = [Job("", -1, name, (), method, str(trial), rig=str(rigs["07" if trial.name.startswith("02") else "02"]) if method == "rig" else "",
                mask="movement")
            for trial in trials for name in FILTERS for method in METHODS]
    out = work / "batch"
    counts = run_jobs(jobs, out, workers=2)
    runs = load_runs([("board", out)])
    boards = {c: aggregate(runs, component=c) for c in COMPONENTS}
    return {"trials": [t.name for t in trials], "jobs": len(jobs), "failed_jobs": counts["failed"], "boards": boards}


def _num(v, digits=3):
    return "-" if v is None else f"{v:.{digits}f}"


def markdown(doc: dict, seconds: float) -> str:
    lines = ["# A leaderboard of the filters on the shipped BROAD trials", "", "`python bench/leaderboard.py`. "
             + __doc__.split("\n\n")[2].replace("\n", " "), ""]
    by_kind = {(agg["kind"], c): agg for c, aggs in doc["boards"].items() for agg in aggs}
    for kind in ("given", "absolute", "fitted"):
        total = by_kind.get((kind, "total"))
        if total is None:
            continue
        groups = [g for g in BROAD_GROUPS if g in total["groups"] and g != "all_trials"]
        lines += [f"## {KINDS[kind]} ({', '.join(sorted({r['scoring'].split('(')[-1].rstrip(')') for r in total['runs']}))})", "",
                  f"Ranked by the mean total RMSE over the {len(total['common'])} trials every filter scored "
                  f"({', '.join(c.split('_')[0] for c in total['common'])}: a filter that fails where the others are worst gains "
                  "nothing by it); then each filter's means over the trials it scored: total, and BROAD's split of it into heading "
                  "and inclination, and its group means; its test against the first is a t interval over the common trials.", "",
                  f"| rank | filter | total on the {len(total['common'])} common | trials (failed) | total | heading | inclination | "
                  + "".join(f"{g} | " for g in groups) + "total vs first | verdict |", "| --- " * (9 + len(groups)) + "|"]
        parts = {c: {r["label"]: r for r in by_kind[(kind, c)]["runs"]} for c in COMPONENTS if (kind, c) in by_kind}
        for row in total["runs"]:
            name = row["label"].split(":", 1)[-1]
            t = row["test"] or {}
            vs = f"{t['difference_deg']:+.3f} [{_num(t['ci_deg'][0])}, {_num(t['ci_deg'][1])}]" if t else "-"
            heading, incl = (parts.get(c, {}).get(row["label"], {}).get("mean_deg") for c in ("heading", "inclination"))
            cells = "".join(f"{_num(row['groups'][g]['mean'])} | " if g in row["groups"] else "- | " for g in groups)
            lines.append(f"| {row['rank'] or '-'} | {name} | {_num(row['common_mean_deg'])} | {row['n']} ({row['failed']}) | "
                         f"{_num(row['mean_deg'])} | {_num(heading)} | "
                         f"{_num(incl)} | {cells}{vs} | {t.get('verdict', '-')} |")
        lines.append("")
    lines += [f"{doc['jobs']} jobs, {doc['failed_jobs']} failed (an alignment refused: counted in the trials' failed column). "
              f"({seconds:.0f} s.) Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0."]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = ap.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        doc = run(Path(tmp))
    text = markdown(doc, time.perf_counter() - start)
    args.out.mkdir(parents=True, exist_ok=True)
    write_result(args.out / "leaderboard.md", text)
    (args.out / "leaderboard.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    print(text)


if __name__ == "__main__":
    main()
