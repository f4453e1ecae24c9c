"""``imubench compare`` across recordings: each run's error over a dataset's recordings (mean, median, BROAD's group
means) and a ranking, with a test between runs that treats each recording as one independent draw.

A run across recordings is one label and scoring (``VQF=out/*/vqf.json`` names every recording's run ``VQF``; a batch
folder's rows are named by their estimator and parameters alike). Runs of one kind (fitted, absolute, as given) are
ranked together, never with another kind: a fit absorbs the mean error an absolute score keeps. The ranking is on the
recordings every run of the kind scored (``common``), so that no run gains by failing where the others are worse.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from imubench.core.intervals import mean_t_interval
from imubench.pipeline import group_means, trial_groups

#: The error an aggregate and its ranking are on: BROAD's total, heading and inclination RMSE.
COMPONENTS = ("total", "heading", "inclination")


def component_rmse(run: Any, component: str) -> float | None:
    """A run's (:class:`imubench.report.compare.Run`'s) RMSE of ``component`` (:data:`COMPONENTS`), degrees, or None where it failed or its input lacks it."""
    if run.status != "ok":
        return None
    value = {"total": (run.stats or {}).get("rmse"), "heading": run.heading_rmse, "inclination": run.inclination_rmse}[component]
    return float(value) if value is not None and math.isfinite(value) else None


def _verdict(lo: float, hi: float, margin_deg: float) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "too few recordings"
    if -margin_deg < lo and hi < margin_deg:
        return "no difference"
    if lo > 0:
        return "first better"
    if hi < 0:
        return "this better"
    return "undecided"


def aggregate(runs: Sequence[Any], *, component: str = "total", margin_deg: float = 0.05, level: float = 0.95,
              patterns: Mapping[str, Sequence[str]] | None = None) -> list[dict[str, Any]]:
    """Per kind of scoring with runs (:class:`imubench.report.compare.Run`) on more than one recording: every run's ``component`` RMSE over the recordings
    (mean, median, how many scored and failed; its group means, :func:`~imubench.pipeline.groups.group_means`, with
    ``patterns`` for groups of one's own), ranked by the mean over the recordings every run of the kind scored
    (``common``; a run that scored none is listed, unranked, and left out of that); each run below the first is tested against it over those recordings: the mean of the per-recording
    differences (this run's less the first's, degrees) with its t interval at ``level`` (a recording is one draw), and a
    verdict ("no difference" inside +-``margin_deg``, "first better", "this better", "undecided", "too few recordings")."""
    if component not in COMPONENTS:
        raise ValueError(f"component {component!r}: expected one of {COMPONENTS}")
    out = []
    kinds = dict.fromkeys(r.kind for r in runs)
    for kind in kinds:
        mine = [r for r in runs if r.kind == kind]
        recordings = list(dict.fromkeys(r.recording for r in mine))
        if len(recordings) < 2:
            continue
        names = list(dict.fromkeys((r.label, r.scoring) for r in mine))
        values: dict[tuple[str, str], dict[str, float]] = {n: {} for n in names}
        failed: dict[tuple[str, str], int] = dict.fromkeys(names, 0)
        for r in mine:
            v = component_rmse(r, component)
            if v is not None:
                values[(r.label, r.scoring)][r.recording] = v
            elif r.status != "ok":
                failed[(r.label, r.scoring)] += 1
        scoring = [n for n in names if values[n]]  # a run with no score anywhere (a 6D filter on the truth) vetoes nothing
        common = [rec for rec in recordings if all(rec in values[n] for n in scoring)]
        rows = []
        for n in names:
            vals = values[n]
            rows.append({"label": n[0], "scoring": n[1], "n": len(vals), "failed": failed[n],
                         "mean_deg": float(np.mean(list(vals.values()))) if vals else None,
                         "median_deg": float(np.median(list(vals.values()))) if vals else None,
                         "common_mean_deg": float(np.mean([vals[c] for c in common])) if common and vals else None,
                         "groups": group_means(vals, patterns), "per_recording_deg": vals, "rank": None, "test": None})
        ranked = sorted((row for row in rows if row["common_mean_deg"] is not None), key=lambda row: row["common_mean_deg"])
        for k, row in enumerate(ranked, start=1):
            row["rank"] = k
            if k > 1:
                first = ranked[0]
                diff = np.array([row["per_recording_deg"][c] - first["per_recording_deg"][c] for c in common])
                mean, lo, hi = mean_t_interval(diff, level)
                row["test"] = {"baseline": first["label"], "difference_deg": mean, "ci_deg": [lo, hi], "n_recordings": len(diff),
                               "verdict": _verdict(lo, hi, margin_deg), "scope": "across recordings, each one draw"}
        rows.sort(key=lambda row: (row["rank"] is None, row["rank"] or 0))
        groups = list(dict.fromkeys(g for row in rows for g in row["groups"]))
        members = {g: [rec for rec in recordings if g in trial_groups(rec, patterns)] for g in groups}
        out.append({"kind": kind, "component": component, "recordings": recordings, "common": common, "groups": groups,
                    "members": members, "runs": rows})
    return out


def _num(value: Any, digits: int = 3) -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.{digits}f}"


def markdown(aggregates: Sequence[dict[str, Any]], names: Mapping[str, str], level: float) -> list[str]:
    """The aggregates as Markdown lines: per kind, one row per run, ranked (``names``: a kind's name in words)."""
    lines: list[str] = []
    for agg in aggregates:
        groups = [g for g in agg["groups"] if g != "all_trials"]
        lines += [f"## Across {len(agg['recordings'])} recordings: {names[agg['kind']]}, {agg['component']} RMSE", "",
                  f"Each run's {agg['component']} RMSE (deg) over the recordings it scored: mean, median, and the mean over each "
                  f"group of recordings (BROAD's groups by a trial's name, every recording weighing alike; n: how many). Ranked "
                  f"by the mean over the {len(agg['common'])} recordings every run here scored; each run below the first: its "
                  f"mean difference from the first there, with its {level:.0%} t interval over recordings (each recording one "
                  "independent draw).", "",
                  "| rank | run | scoring | recordings (failed) | mean | median | on common | " + "".join(f"{g} | " for g in groups)
                  + "vs first | verdict |", "| --- " * (9 + len(groups)) + "|"]
        for row in agg["runs"]:
            t = row["test"] or {}
            vs = (f"{t['difference_deg']:+.3f} [{_num(t['ci_deg'][0])}, {_num(t['ci_deg'][1])}] over {t['n_recordings']}"
                  if t else "-")
            cells = "".join(f"{_num(row['groups'][g]['mean'])} ({row['groups'][g]['n']}) | " if g in row["groups"] else "- | " for g in groups)
            lines.append(f"| {row['rank'] or '-'} | {row['label']} | {row['scoring']} | {row['n']} ({row['failed']}) | "
                         f"{_num(row['mean_deg'])} | {_num(row['median_deg'])} | {_num(row['common_mean_deg'])} | {cells}{vs} | "
                         f"{t.get('verdict', '-')} |")
        lines.append("")
    return lines


def table(aggregates: Sequence[dict[str, Any]]) -> tuple[list[str], list[list[Any]]]:
    """The aggregates as one flat table (CSV, full precision): a row per kind and run; a group's mean in its column."""
    groups = list(dict.fromkeys(g for agg in aggregates for g in agg["groups"]))
    header = ["kind", "component", "rank", "label", "scoring", "recordings", "failed", "mean_deg", "median_deg", "common_mean_deg",
              *(f"{g}_mean_deg" for g in groups), "baseline", "difference_deg", "difference_ci_low", "difference_ci_high", "verdict"]
    rows = []
    for agg in aggregates:
        for row in agg["runs"]:
            t = row["test"] or {}
            ci = t.get("ci_deg") or ["", ""]
            rows.append([agg["kind"], agg["component"], row["rank"], row["label"], row["scoring"], row["n"], row["failed"], row["mean_deg"],
                         row["median_deg"], row["common_mean_deg"], *((row["groups"].get(g) or {}).get("mean") for g in groups),
                         t.get("baseline"), t.get("difference_deg"), ci[0], ci[1], t.get("verdict")])
    return header, [["" if v is None else v for v in r] for r in rows]


def draw(agg: dict[str, Any], title: str, path_stem: Any, *, overwrite: bool) -> list[Any]:
    """A bar chart of one kind's aggregate, as BROAD's group bar plot: per group of recordings (``all_trials`` first),
    each run's mean ``component`` RMSE over the group's recordings, the runs in their ranking's order and colours, a
    dot per recording over each bar (the spread a mean hides). PNG and PDF."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from imubench.report.save import save_figure

    rows = [r for r in agg["runs"] if r["n"]]
    groups = agg["groups"]
    if not rows or not groups:
        return []
    colours = plt.get_cmap("tab10" if len(rows) <= 10 else "tab20").colors
    width = 0.8 / len(rows)
    fig, ax = plt.subplots(figsize=(min(12.0, max(6.5, 0.9 * len(groups) + 0.15 * len(rows) * len(groups))), 4.6), layout="constrained")
    for k, row in enumerate(rows):
        x = np.arange(len(groups)) - 0.4 + width * (k + 0.5)
        means = [row["groups"].get(g, {}).get("mean", np.nan) for g in groups]
        ax.bar(x, means, width=width * 0.92, color=colours[k % len(colours)], label=f"{row['rank'] or '-'}. {row['label']}")
        for j, g in enumerate(groups):  # the recordings behind each mean
            vals = [row["per_recording_deg"][rec] for rec in agg["members"][g] if rec in row["per_recording_deg"]]
            ax.plot(np.full(len(vals), x[j]), vals, ".", color="black", ms=3, alpha=0.6)
    ax.set_xticks(np.arange(len(groups)), [f"{g.replace('_', ' ')}\n(n={max(r['groups'].get(g, {}).get('n', 0) for r in rows)})" for g in groups],
                  fontsize=8)
    ax.set(ylabel=f"{agg['component']} RMSE [deg]", title=title)
    ax.set_ylim(bottom=0)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, frameon=False, ncols=min(len(rows), 4), loc="upper center", bbox_to_anchor=(0.5, -0.16))
    written = save_figure(fig, path_stem.parent, path_stem.name, overwrite=overwrite, tight=False)
    plt.close(fig)
    return written

