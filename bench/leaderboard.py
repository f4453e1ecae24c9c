"""A leaderboard of the attitude filters on the shipped BROAD trials and the virtual lab: as given, absolute and fitted (issue 40).

Run: python bench/leaderboard.py [--out bench/results]

Every filter imubench runs on a raw IMU (VQF 6D and 9D, Madgwick, Mahony, imufusion, the WB-3 EKF) on every trial in
data/broad, over BROAD's ``movement`` mask, three ways: ``none`` (the dataset's own alignment: BROAD's evaluation, "as
given"), ``rig`` (absolute: a rig calibrated on trial 02, and on 07 for trial 02 itself; nothing fitted to the filter's
output) and ``fast`` (fitted: q_world, q_body and the clock fitted to the filter's output, which absorbs its mean
error); and on the virtual lab's trials A-D (seed 0, the WB-3's raw IMU), on the true alignment, by a rig calibrated on
trial B of the seed, and fitted. One batch (:func:`imubench.experiments.batch.run_jobs`), then ``imubench compare``'s aggregate
(:func:`imubench.report.aggregate.aggregate`) per kind and component: each filter's mean total, heading and inclination
RMSE over the trials, BROAD's group means, its rank on the trials every filter scored, and its test against the first
(a t interval over the trials). A failed alignment is counted, not scored. Writes leaderboard.md, .json and a figure, leaderboard.png.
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
SIM_TRIALS = ("A", "B", "C", "D")
SIM_METHODS = ("truth", "rig", "fast")  # the virtual lab's "as given" is its true alignment
COMPONENTS = ("total", "heading", "inclination")


def run(work: Path) -> dict:
    from imubench.cli.main import main as cli

    trials = sorted((REPO / "data" / "broad").glob("*.hdf5"))
    rigs = {}
    for key in ("02", "07"):
        path = next(t for t in trials if t.name.startswith(key))
        session = load_session(reference=f"{path}#optical", devices=[("imu", f"{path}#imu")], raw=True)
        rigs[key] = work / f"rig_{key}.json"
        write_json(calibrate(session).as_dict(), rigs[key])
    # the virtual lab's trials A-D (seed 0) with a rig calibrated on its trial B of the same seed, as `imubench paper` does
    assert cli(["-q", "simulate", "B", "--out", str(work / "B"), "--seed", "0"]) == 0
    assert cli(["-q", "calibrate", str(work / "B"), "--only", "wb3", "--out", str(work / "rig_B.json")]) == 0
    jobs = [Job("", -1, name, (), method, str(trial), rig=str(rigs["07" if trial.name.startswith("02") else "02"]) if method == "rig" else "",
                mask="movement")
            for trial in trials for name in FILTERS for method in METHODS]
    jobs += [Job(trial, 0, name, (), method, rig=str(work / "rig_B.json") if method == "rig" else "")
             for trial in SIM_TRIALS for name in FILTERS for method in SIM_METHODS]
    out = work / "batch"
    counts = run_jobs(jobs, out, workers=2)
    runs = load_runs([("board", out)])
    datasets = {"BROAD": [r for r in runs if not r.recording.startswith("trial ")],
                "virtual lab": [r for r in runs if r.recording.startswith("trial ")]}
    boards = {d: {c: aggregate(rs, component=c) for c in COMPONENTS} for d, rs in datasets.items()}
    return {"trials": [t.name for t in trials], "sim_trials": list(SIM_TRIALS), "jobs": len(jobs), "failed_jobs": counts["failed"],
            "boards": boards}


def draw(doc: dict, path: Path) -> None:
    """Per dataset, each filter's mean total RMSE over the trials every filter scored, as given (or on the true
    alignment), absolute and fitted side by side, a dot per trial: absolute and fitted told apart by colour and hatch."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    import numpy as np

    colours = {"given": "#4daf4a", "truth": "#999999", "absolute": "#ff7f00", "fitted": "#377eb8"}
    hatches = {"given": "..", "truth": "xx", "absolute": "//", "fitted": ""}
    fig, axes = plt.subplots(1, len(doc["boards"]), figsize=(12, 4.6), layout="constrained")
    for ax, (dataset, board) in zip(np.atleast_1d(axes), doc["boards"].items()):
        aggs = {a["kind"]: a for a in board["total"]}
        kinds = [k for k in ("given", "truth", "absolute", "fitted") if k in aggs]
        order = [r["label"] for r in aggs.get("absolute", aggs[kinds[0]])["runs"]]  # the absolute ranking's order
        width = 0.8 / len(kinds)
        for j, kind in enumerate(kinds):
            rows = {r["label"]: r for r in aggs[kind]["runs"]}
            x = np.arange(len(order)) - 0.4 + width * (j + 0.5)
            ax.bar(x, [rows[f]["common_mean_deg"] if f in rows and rows[f]["common_mean_deg"] is not None else np.nan for f in order],
                   width=0.92 * width, color=colours[kind], hatch=hatches[kind], alpha=0.8, edgecolor="black", linewidth=0.4,
                   label=f"{KINDS[kind]} (mean over the {len(aggs[kind]['common'])} trials every filter scored)")
            for k, f in enumerate(order):
                own = rows[f]["per_recording_deg"] if f in rows else {}
                vals = [own[c] for c in aggs[kind]["common"] if c in own]  # none for a run that scored nothing
                ax.plot(np.full(len(vals), x[k]), vals, ".", color="black", ms=3)
        ax.set_xticks(np.arange(len(order)), [_name(f) for f in order])
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))  # 2, 5, 10: not 2 x 10^0
        lo, hi = ax.get_ylim()
        if hi / lo < 20:  # minor labels only where a decade or so is shown: over two they crowd
            ax.yaxis.set_minor_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
            ax.tick_params(axis="y", which="minor", labelsize=7)
        else:
            ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set(ylabel="total RMSE [deg] (log)", title=f"{dataset}: {len(board['total'][0]['recordings'])} trials")
        ax.grid(True, axis="y", which="both", alpha=0.3)
        ax.legend(fontsize=7, frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.08))  # under the axes: none over a bar
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _name(label: str) -> str:
    """A batch run's label as a filter's name: ``board:vqf9d seed 0`` -> ``vqf9d``."""
    return label.split(":", 1)[-1].split(" seed ")[0]


def _num(v, digits=3):
    return "-" if v is None else f"{v:.{digits}f}"


def markdown(doc: dict, seconds: float) -> str:
    lines = ["# A leaderboard of the filters: the shipped BROAD trials and the virtual lab", "", "`python bench/leaderboard.py`. "
             + __doc__.split("\n\n")[2].replace("\n", " "), "", "![the leaderboard](leaderboard.png)", ""]
    for dataset, board in doc["boards"].items():
        by_kind = {(agg["kind"], c): agg for c, aggs in board.items() for agg in aggs}
        for kind in ("given", "truth", "absolute", "fitted"):
            total = by_kind.get((kind, "total"))
            if total is None:
                continue
            groups = [g for g in BROAD_GROUPS if g in total["groups"] and g != "all_trials"]
            trials = ", ".join(c.split("_")[0] if not c.startswith("trial ") else c.split()[1] for c in total["common"])
            lines += [f"## {dataset}: {KINDS[kind]} ({', '.join(sorted({r['scoring'].split('(')[-1].rstrip(')') for r in total['runs']}))})",
                      "", f"Ranked by the mean total RMSE over the {len(total['common'])} trials every filter scored ({trials}: a "
                      "filter that fails where the others are worst gains nothing by it); then each filter's means over the trials "
                      "it scored: total, and BROAD's split of it into heading and inclination, and its group means; its test against "
                      "the first is a t interval over the common trials.", "",
                      f"| rank | filter | total on the {len(total['common'])} common | trials (failed) | total | heading | inclination | "
                      + "".join(f"{g} | " for g in groups) + "total vs first | verdict |", "| --- " * (9 + len(groups)) + "|"]
            parts = {c: {r["label"]: r for r in by_kind[(kind, c)]["runs"]} for c in COMPONENTS if (kind, c) in by_kind}
            for row in total["runs"]:
                name = _name(row["label"])
                t = row["test"] or {}
                vs = f"{t['difference_deg']:+.3f} [{_num(t['ci_deg'][0])}, {_num(t['ci_deg'][1])}]" if t else "-"
                heading, incl = (parts.get(c, {}).get(row["label"], {}).get("mean_deg") for c in ("heading", "inclination"))
                cells = "".join(f"{_num(row['groups'][g]['mean'])} | " if g in row["groups"] else "- | " for g in groups)
                lines.append(f"| {row['rank'] or '-'} | {name} | {_num(row['common_mean_deg'])} | {row['n']} ({row['failed']}) | "
                             f"{_num(row['mean_deg'])} | {_num(heading)} | {_num(incl)} | {cells}{vs} | {t.get('verdict', '-')} |")
            lines.append("")
    lines += [f"{doc['jobs']} jobs, {doc['failed_jobs']} failed (an alignment refused: counted in the trials' failed column). "
              f"({seconds:.0f} s.) Data: BROAD, Laidig et al., Data 6(7):72, 2021, CC BY 4.0."]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    ap.add_argument("--render", action="store_true", help="draw leaderboard.png again from leaderboard.json (no job runs)")
    args = ap.parse_args()
    if args.render:
        draw(json.loads((args.out / "leaderboard.json").read_text()), args.out / "leaderboard.png")
        return
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        doc = run(Path(tmp))
    text = markdown(doc, time.perf_counter() - start)
    args.out.mkdir(parents=True, exist_ok=True)
    write_result(args.out / "leaderboard.md", text)
    (args.out / "leaderboard.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    draw(doc, args.out / "leaderboard.png")
    print(text)


if __name__ == "__main__":
    main()
