"""``imubench compare``: saved results side by side (evo's ``evo_res``, with a paired test and the fitted and
absolute scores kept apart).

Inputs are score JSONs (what ``imubench score`` writes as JSON; with the per-sample error file the same command wrote,
which the JSON names), per-sample error files (:func:`imubench.pipeline.score.per_sample_errors`) and batch output
folders (what ``imubench batch`` writes).
Each gives runs: one device scored one way on one recording. Runs are grouped by recording (the reference
file's digest where the JSON has it); within a recording, each run's statistics of the total error (evo's
rmse, mean, median, std, min, max, sse, and the p95), its relative errors and heading drift are one row, and
each run with per-sample errors is tested against the first run of the same kind (fitted, absolute, as given)
on the samples both scored: a paired moving-block bootstrap of the difference of their RMS errors (a t interval
on its standard error)
(:func:`imubench.measures.metrics.paired_rms_difference`). A fitted score and an absolute one are never compared:
a fit absorbs the mean error the absolute score keeps.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.pipeline import ErrorStats, paired_block, paired_rms_difference, scoring_kind

#: evo's statistics and the 95th percentile, in table order.
STATS = ("rmse", "mean", "median", "std", "min", "max", "p95", "sse")
#: Kinds of scoring: only runs of one kind are compared with each other.
KINDS = {"fitted": "fitted", "absolute": "absolute", "given": "as given", "truth": "true alignment"}
SAMPLE_COLUMNS = ("device", "t_s", "scored", "total_err_deg")


@dataclass(frozen=True)
class Run:
    """One device scored one way on one recording.

    Attributes:
        label: the run's name (the input's, or ``LABEL=`` given with it), with the device and scoring.
        recording: the recording's name; ``key``: what groups runs of one recording (the reference's digest).
        device, method: the scored device and the alignment method; ``kind``: fitted, absolute, given or truth.
        status: ``ok``, or why there is no score (``failed: ...``).
        stats: the total error's statistics (:data:`STATS`, degrees), None where the input has only the RMS.
        relative: window -> the relative errors' statistics (``n_pairs`` and :data:`STATS`).
        drift: the heading drift (``rate_deg_per_min``, ``ci_deg_per_min``), or None.
        by_motion: the total error's statistics ``at_rest`` and ``moving`` (the score JSON's ``by_motion``), or None.
        settling: the total error's convergence and excursions (the score JSON's ``settling``), or None.
        consistency: the NEES of the estimator's stated covariance (the score JSON's ``consistency``), or None.
        t_s, errors_deg: the scored samples' reference times and total errors (degrees), where a samples file gives them.
        source: the file the run was read from.
        heading_rmse, inclination_rmse: BROAD's split of the total error (degrees RMS: about the vertical, and of the
            vertical), or None where the input does not hold them (a samples file).
    """

    label: str
    recording: str
    key: str
    device: str
    method: str
    kind: str
    status: str
    stats: dict[str, float] | None
    relative: dict[str, dict[str, float]]
    drift: dict[str, Any] | None
    by_motion: dict[str, Any] | None = None
    settling: dict[str, Any] | None = None
    consistency: dict[str, Any] | None = None
    t_s: np.ndarray | None = dataclasses.field(default=None, repr=False)
    errors_deg: np.ndarray | None = dataclasses.field(default=None, repr=False)
    source: str = ""
    heading_rmse: float | None = None
    inclination_rmse: float | None = None

    @property
    def scoring(self) -> str:
        return f"{KINDS[self.kind]} ({self.method})"


def _samples(path: Path, component: str = "total") -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Per device, the scored samples' times and errors of ``component`` (``total``, ``heading``, ``inclination``:
    BROAD's) of a per-sample error file (:data:`SAMPLE_COLUMNS`), and the same of the absolute score beside the fitted
    one (``absolute_<component>_err_deg``, where it is finite; empty where the file has no such column), from one read."""
    from imubench.io.results import read_columns

    columns = (*SAMPLE_COLUMNS[:3], f"{component}_err_deg")
    cols = read_columns(path, columns, "per-sample error file (of imubench score)")
    devices = np.asarray(cols["device"]).astype(str)
    t_all = np.asarray(cols["t_s"], dtype=float)

    def per_device(values: np.ndarray, scored: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        out = {}
        for name in dict.fromkeys(devices.tolist()):
            sel = (devices == name) & scored
            t, e = t_all[sel], values[sel]
            if not np.all(np.isfinite(t)) or not np.all(np.isfinite(e)):
                raise ImubenchError(f"device {name!r}: a scored sample without a finite time or {component} error", source=path)
            out[name] = (t, e)
        return out

    fitted = per_device(np.asarray(cols[columns[-1]], dtype=float), np.asarray(cols["scored"], dtype=float) > 0)
    absolute = cols.get(f"absolute_{component}_err_deg")
    if absolute is None:
        return fitted, {}
    absolute = np.asarray(absolute, dtype=float)
    return fitted, per_device(absolute, np.isfinite(absolute))


def _recording_of(doc: dict[str, Any]) -> tuple[str, str]:
    """A score JSON's recording: its name (the reference file, with its folder for a recording folder's file) and
    its grouping key (the reference file's digest where the JSON's provenance has it)."""
    source = str((doc.get("reference") or {}).get("source") or "?")
    path = Path(source.split("#")[0])
    name = f"{path.parent.name}/{path.name}" if path.parent.name and path.suffix == ".csv" else path.name
    if "#" in source:
        name += "#" + source.split("#", 1)[1]
    digests = {str(i.get("path")): i.get("sha256") for i in ((doc.get("provenance") or {}).get("inputs") or [])}
    digest = digests.get(source.split("#")[0]) or next((d for p, d in digests.items() if Path(p).name == path.name), None)
    return name, str(digest or name)


def _from_score(label: str, path: Path, doc: dict[str, Any], component: str = "total") -> list[Run]:
    recording, key = _recording_of(doc)
    method = str(doc.get("align") or "none")
    samples, absolute_samples = {}, {}
    linked = (doc.get("outputs") or {}).get("samples")
    if linked:
        file = (path.parent / linked)
        if not file.is_file():
            raise ImubenchError(f"the score names its samples file {linked}, which is not there (moved? give it as an input)", source=path)
        samples, absolute_samples = _samples(file, component)
    runs = []
    devices = doc.get("devices") or {}
    for name, dev in devices.items():
        tag = label if len(devices) == 1 else f"{label}:{name}"
        status = str(dev.get("status") or "ok")
        if status != "ok":
            failure = "; ".join((dev.get("alignment") or {}).get("failure") or []) or status
            runs.append(Run(tag, recording, key, name, method, scoring_kind(method), f"failed: {failure}", None, {}, None, source=str(path)))
            continue
        t, e = samples.get(name, (None, None))
        runs.append(Run(tag, recording, key, name, method, scoring_kind(method), "ok", (dev.get("stats_deg") or {}).get("total"),
                        dev.get("relative_deg") or {}, dev.get("heading_drift"), dev.get("by_motion"), dev.get("settling"),
                        dev.get("consistency"), t_s=t, errors_deg=e, source=str(path), heading_rmse=dev.get("heading_rmse_deg"),
                        inclination_rmse=dev.get("inclination_rmse_deg")))
        absolute = dev.get("absolute") or {}
        if absolute.get("method") and not absolute.get("unavailable"):
            t_abs, e_abs = absolute_samples.get(name, (None, None))
            runs.append(Run(tag, recording, key, name, str(absolute["method"]), "absolute", "ok",
                            (absolute.get("stats_deg") or {}).get("total"), absolute.get("relative_deg") or {},
                            absolute.get("heading_drift"), absolute.get("by_motion"), absolute.get("settling"),
                            absolute.get("consistency"), t_s=t_abs, errors_deg=e_abs, source=str(path),
                            heading_rmse=absolute.get("heading_rmse_deg"), inclination_rmse=absolute.get("inclination_rmse_deg")))
    return runs


def _from_samples_file(label: str, path: Path, component: str = "total") -> list[Run]:
    runs = []
    per_device = _samples(path, component)[0]
    for name, (t, e) in per_device.items():
        tag = label if len(per_device) == 1 else f"{label}:{name}"
        st = ErrorStats.of(e).as_dict() if len(e) else None
        runs.append(Run(tag, "(samples files)", "(samples files)", name, "?", "given", "ok" if len(e) else "failed: no scored sample",
                        st, {}, None, t_s=t, errors_deg=e, source=str(path)))
    return runs


def _from_batch(label: str, folder: Path) -> list[Run]:
    from imubench.io.results import read_columns
    from imubench.pipeline import group_of

    file = folder / "results.parquet" if (folder / "results.parquet").is_file() else folder / "results.csv"
    cols = read_columns(file, ("estimator", "params", "method", "total_rmse_deg", "error", "device"), "batch results table")
    rows = [dict(zip(cols, values)) for values in zip(*cols.values())]
    runs = []
    for row in rows:
        recording = group_of(row)
        params = "" if row["params"] in ("{}", None) or (isinstance(row["params"], float) and math.isnan(row["params"])) else f" {row['params']}"
        seed = row.get("seed")
        seed_tag = f" seed {int(seed)}" if isinstance(seed, (int, float)) and not (isinstance(seed, float) and math.isnan(seed)) else ""
        tag = f"{label}:{row['estimator']}{params}{seed_tag}"
        error = row.get("error")
        failed = isinstance(error, str) and bool(error)
        rmse = row.get("total_rmse_deg")
        method = str(row["method"])
        runs.append(Run(tag, recording, recording, str(row.get("device") or "-"), method, scoring_kind(method),
                        f"failed: {error}" if failed else "ok", None if failed else {"rmse": float(rmse)}, {}, None, source=str(file),
                        heading_rmse=_finite(row.get("heading_rmse_deg")), inclination_rmse=_finite(row.get("inclination_rmse_deg"))))
    return runs


def _finite(value: Any) -> float | None:
    """A table cell as a number, or None where it is empty (NaN) or missing (an older batch table)."""
    return float(value) if isinstance(value, (int, float)) and math.isfinite(value) else None


def load_runs(inputs: Sequence[tuple[str | None, Path]], component: str = "total") -> list[Run]:
    """The runs of each input (``(label or None, path)``): a score JSON, a samples file or a batch folder; the per-sample
    errors (the paired test's and the figures') of ``component`` (``total``, ``heading``, ``inclination``: BROAD's)."""
    from imubench.io import read_json

    runs: list[Run] = []
    for label, path in inputs:
        p = Path(path)
        name = label or (p.name if p.is_dir() else p.stem)
        if p.is_dir():
            if not ((p / "results.parquet").is_file() or (p / "results.csv").is_file()):
                raise ImubenchError("expected a batch output folder (with results.parquet or results.csv)", source=p)
            runs += _from_batch(name, p)
        elif p.suffix.lower() == ".json":
            doc = read_json(p, "score JSON")
            if not isinstance(doc, dict) or "devices" not in doc or "reference" not in doc:
                raise ImubenchError("expected a score JSON (what imubench score writes): it has no devices and reference", source=p)
            runs += _from_score(name, p, doc, component)
        elif p.suffix.lower() in (".csv", ".parquet"):
            runs += _from_samples_file(name, p, component)
        elif not p.exists():
            raise ImubenchError("no such file or folder", source=p)
        else:
            raise ImubenchError("expected a score JSON, a samples file (.csv, .parquet) or a batch output folder", source=p)
    labels = [(r.recording, r.label, r.scoring) for r in runs]
    twice = sorted({f"{lab} ({sc})" for rec, lab, sc in labels if labels.count((rec, lab, sc)) > 1})
    if twice:
        raise ImubenchError(f"two inputs give the same run names {twice}: name them (LABEL=FILE)")
    return runs


def select_runs(runs: Sequence[Run], patterns: Sequence[str]) -> list[Run]:
    """The runs whose label matches one of the shell ``patterns`` (``fnmatch``'s; all of them where there is none); an
    error naming the labels where a pattern matches none."""
    import fnmatch

    if not patterns:
        return list(runs)
    labels = list(dict.fromkeys(r.label for r in runs))
    unmatched = [p for p in patterns if not any(fnmatch.fnmatchcase(lab, p) for lab in labels)]
    if unmatched:
        raise ImubenchError(f"no run is named as {unmatched} (the runs: {labels})", option="runs")
    return [r for r in runs if any(fnmatch.fnmatchcase(r.label, p) for p in patterns)]


def compare(runs: Sequence[Run], *, margin_deg: float = 0.05, level: float = 0.95, seed: int = 0, component: str = "total",
            groups: Mapping[str, Sequence[str]] | None = None) -> dict[str, Any]:
    """The comparison: per recording, every run's row and, for each run with per-sample errors, its paired test
    against the first run of its kind with them (``baseline``); across recordings, each run's ``component`` RMSE
    aggregated and ranked (:func:`imubench.report.aggregate.aggregate`, ``groups``: groups of one's own, group ->
    shell patterns on a recording's name)."""
    from imubench.report.aggregate import aggregate

    by_recording: dict[str, dict[str, Any]] = {}
    for r in runs:
        g = by_recording.setdefault(r.key, {"recording": r.recording, "runs": [], "tests": []})
        g["runs"].append(r)
    out = []
    for g in by_recording.values():
        rows = []
        baselines: dict[str, Run] = {}
        for r in g["runs"]:
            row = {"label": r.label, "device": r.device, "scoring": r.scoring, "kind": r.kind, "status": r.status,
                   "stats_deg": r.stats, "heading_rmse_deg": r.heading_rmse, "inclination_rmse_deg": r.inclination_rmse,
                   "relative_deg": r.relative, "heading_drift": r.drift, "by_motion": r.by_motion,
                   "settling": r.settling, "consistency": r.consistency, "source": r.source, "test": None}
            if r.errors_deg is not None and r.status == "ok":
                base = baselines.setdefault(r.kind, r)
                if base is not r:
                    common, ia, ib = np.intersect1d(base.t_s, r.t_s, return_indices=True)
                    if len(common) < 2:
                        row["test"] = {"baseline": base.label, "verdict": "no common samples"}
                    else:
                        d = paired_rms_difference(base.errors_deg[ia], r.errors_deg[ib], block=paired_block(common), margin_deg=margin_deg,
                                                  level=level, seed=seed)
                        verdict = {"A better": f"{base.label} better", "B better": f"{r.label} better"}.get(d.verdict, d.verdict)
                        row["test"] = {"baseline": base.label, **d.as_dict(), "verdict": verdict,
                                       "scope": "this recording's samples (bench/results/paired_power.md)"}
            rows.append(row)
        out.append({"recording": g["recording"], "rows": rows})
    return {"schema": "imubench-compare", "schema_version": 1, "margin_deg": margin_deg, "level": level, "component": component,
            "recordings": out,
            "aggregates": aggregate(runs, component=component, margin_deg=margin_deg, level=level, patterns=groups)}


def _windows(doc: dict[str, Any]) -> list[str]:
    return list(dict.fromkeys(w for rec in doc["recordings"] for row in rec["rows"] for w in (row["relative_deg"] or {})))


def _num(value: Any, digits: int = 3) -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.{digits}f}"


def table_rows(doc: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """The comparison as one flat table (CSV): its header and rows (numbers with full precision)."""
    windows = _windows(doc)
    header = ["recording", "label", "device", "scoring", "status", *STATS, "heading_rmse", "inclination_rmse", "rest_rmse", "moving_rmse", *(f"relative_{w}_rmse" for w in windows),
              "heading_drift_deg_per_min", "heading_drift_ci_low", "heading_drift_ci_high", "convergence_s", "excursions",
              "mean_nees", "nees_verdict",
              "baseline", "rmse_difference_deg",
              "difference_ci_low", "difference_ci_high", "verdict"]
    rows = []
    for rec in doc["recordings"]:
        for row in rec["rows"]:
            st, dr, test = row["stats_deg"] or {}, row["heading_drift"] or {}, row["test"] or {}
            ci = dr.get("ci_deg_per_min") or [None, None]
            tci = test.get("ci_deg") or [None, None]
            rows.append([rec["recording"], row["label"], row["device"], row["scoring"], row["status"],
                         *(st.get(k, "") for k in STATS), row.get("heading_rmse_deg"), row.get("inclination_rmse_deg"),
                         *((row["by_motion"] or {}).get(k, {}).get("rmse", "") for k in ("at_rest", "moving")),
                         *((row["relative_deg"] or {}).get(w, {}).get("rmse", "") for w in windows),
                         dr.get("rate_deg_per_min", ""), ci[0] if ci[0] is not None else "", ci[1] if ci[1] is not None else "",
                         (row["settling"] or {}).get("convergence_s", ""), len((row["settling"] or {}).get("excursions") or []) if row["settling"] else "",
                         (row["consistency"] or {}).get("mean_nees", ""), (row["consistency"] or {}).get("verdict", ""),
                         test.get("baseline", ""), test.get("difference_deg", ""), tci[0] if tci[0] is not None else "",
                         tci[1] if tci[1] is not None else "", test.get("verdict", "")])
    return header, [["" if v is None else v for v in r] for r in rows]


def markdown(doc: dict[str, Any]) -> str:
    """One table per recording, the fitted, absolute and as-given runs apart, and each paired test's verdict."""
    windows = _windows(doc)
    lines = ["# imubench compare", "",
             f"Total error statistics in degrees over each run's scored samples (evo's, and the p95), and the RMS at rest and in "
             f"motion (the reference turning under or over 0.1 rad/s); relative errors' RMS over "
             f"each window; the heading drift in deg/min with its 95 % interval; the mean NEES of an estimator's stated "
             f"attitude covariance (3 if it is right) and its verdict. Each run with per-sample errors is compared "
             f"with the first run of its kind on the samples both scored: RMS(run) - RMS(baseline) of the "
             f"{doc.get('component', 'total')} error with its {doc['level']:.0%} "
             f"interval (a t interval on a paired moving-block bootstrap's standard error, ten blocks); \"no difference\": "
             f"the interval lies inside +-{doc['margin_deg']:g} deg; "
             "\"undecided\": it holds 0 and reaches beyond that. Fitted scores absorb the mean error an absolute score keeps: "
             "they are in separate tables and never compared with each other. Within one recording a run's samples are no "
             "independent draws of its error (a filter's error wanders over tens of seconds): on the virtual lab two runs of one "
             "filter that differ only in their sensor noise were called different by this test in far more than 5 % of "
             "recordings (bench/results/paired_power.md), so its verdict is about this recording's samples only; the test "
             "across recordings below, each recording one draw, is the one that held its level.", ""]
    from imubench.report.aggregate import markdown as aggregate_markdown

    lines += aggregate_markdown(doc.get("aggregates") or [], KINDS, doc["level"])
    for rec in doc["recordings"]:
        for kind, name in KINDS.items():
            rows = [r for r in rec["rows"] if r["kind"] == kind]
            if not rows:
                continue
            lines += [f"## {rec['recording']}: {name}", "",
                      "| run | device | scoring | rmse | heading | inclination | mean | median | std | min | max | p95 | at rest | "
                      "moving | " + "".join(f"relative {w} | " for w in windows) + "heading drift | NEES | vs first | verdict |",
                      "| --- " * (18 + len(windows)) + "|"]
            for r in rows:
                st = r["stats_deg"] or {}
                if r["status"] != "ok":
                    lines.append(f"| {r['label']} | {r['device']} | {r['scoring']} | {r['status']} |" + " |" * (16 + len(windows)))
                    continue
                dr = r["heading_drift"] or {}
                ci = dr.get("ci_deg_per_min") or [float("nan")] * 2
                drift = (f"{_num(dr.get('rate_deg_per_min'))} [{_num(ci[0])}, {_num(ci[1])}]" if dr else "-")
                t = r["test"] or {}
                vs = (f"{t['difference_deg']:+.3f} [{t['ci_deg'][0]:+.3f}, {t['ci_deg'][1]:+.3f}] vs {t['baseline']}"
                      if "difference_deg" in t else "-")
                motion = r["by_motion"] or {}
                nees = r["consistency"] or {}
                split = f"{_num(r.get('heading_rmse_deg'))} | {_num(r.get('inclination_rmse_deg'))}"
                lines.append(f"| {r['label']} | {r['device']} | {r['scoring']} | {_num(st.get(STATS[0]))} | {split} | "
                             + " | ".join(_num(st.get(k)) for k in STATS[1:7])
                             + " | " + " | ".join(_num(motion.get(k, {}).get("rmse")) for k in ("at_rest", "moving"))
                             + " | " + "".join(f"{_num((r['relative_deg'] or {}).get(w, {}).get('rmse'))} | " for w in windows)
                             + f"{drift} | " + (f"{_num(nees.get('mean_nees'), 1)} ({nees['verdict']})" if nees else "-")
                             + f" | {vs} | {t.get('verdict', '-')} |")
            lines.append("")
    return "\n".join(lines)


def _tex(text: str) -> str:
    return "".join({"_": r"\_", "&": r"\&", "%": r"\%", "#": r"\#", "$": r"\$", "{": r"\{", "}": r"\}"}.get(c, c) for c in str(text))


def latex(doc: dict[str, Any]) -> str:
    """A LaTeX table (booktabs) per recording: rmse, and rpg's "mean, median (min, max)" form."""
    out = []
    for rec in doc["recordings"]:
        out += [r"\begin{table}[ht]", r"\centering", r"\begin{tabular}{lllrl}", r"\toprule",
                r"run & device & scoring & RMSE (deg) & mean, median (min, max) (deg) \\", r"\midrule"]
        for r in rec["rows"]:
            st = r["stats_deg"] or {}
            spread = (f"{_num(st.get('mean'))}, {_num(st.get('median'))} ({_num(st.get('min'))}, {_num(st.get('max'))})"
                      if "mean" in st else "-")
            value = _num(st.get("rmse")) if r["status"] == "ok" else _tex(r["status"].split(":")[0])
            out.append(f"{_tex(r['label'])} & {_tex(r['device'])} & {_tex(r['scoring'])} & {value} & {spread} \\\\")
        out += [r"\bottomrule", r"\end{tabular}", f"\\caption{{{_tex(rec['recording'])}: total error}}", r"\end{table}", ""]
    return "\n".join(out)


def draw(runs: Sequence[Run], recording: str, path_stem: Path, *, overwrite: bool, component: str = "total") -> list[Path]:
    """One figure of a recording's runs with per-sample errors: the total error over time, box plots of the
    per-sample errors and their empirical CDF (log axis: the tail shows); runs with the same errors are drawn
    once, under their names joined by "="; each kind of scoring in its own hue (fitted blue, absolute orange, as given
    green, true alignment grey; a shade per run), told apart too by the CDF's line
    (fitted solid, absolute dashed, as given dotted) and the box's hatch. PNG and PDF."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from imubench.report.save import save_figure

    shown: list[tuple[str, Run]] = []  # runs with the same errors at the same samples are drawn once, named together
    for r in (r for r in runs if r.errors_deg is not None and r.status == "ok" and len(r.errors_deg)):
        same = next((k for k, (_, o) in enumerate(shown) if np.array_equal(o.t_s, r.t_s) and np.array_equal(o.errors_deg, r.errors_deg)), None)
        if same is None:
            shown.append((r.label, r))
        else:
            shown[same] = (f"{shown[same][0]} = {r.label}", shown[same][1])
    if not shown:
        return []
    mine = [r for _, r in shown]
    names = [name for name, _ in shown]
    # each kind of scoring its own hue (fitted and absolute runs of one filter are not one colour), the CDF's line
    # style and the box's hatch; the time panel's lines solid (a dotted line of a jagged error reads as scattered dots)
    palettes = {"fitted": "Blues", "absolute": "Oranges", "given": "Greens", "truth": "Greys"}  # a hue per kind, a shade per run
    count = {kind: sum(r.kind == kind for r in mine) for kind in palettes}
    seen: dict[str, int] = {}
    colours = []
    for r in mine:
        k = seen[r.kind] = seen.get(r.kind, -1) + 1
        colours.append(plt.get_cmap(palettes[r.kind])(0.9 - 0.55 * k / max(count[r.kind] - 1, 1)))
    styles = {"fitted": "-", "absolute": "--", "given": ":", "truth": "-."}
    hatches = {"fitted": "", "absolute": "//", "given": "..", "truth": "xx"}
    fig = plt.figure(figsize=(11, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=(1.0, 1.1))
    ax_t, ax_box, ax_cdf = fig.add_subplot(grid[0, :]), fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    for k, r in enumerate(mine):
        c = colours[k]
        t, e = _envelope(r.t_s, r.errors_deg)  # with a NaN, a break, in each unscored span
        ax_t.plot(t, e, lw=0.7, color=c, label=f"{names[k]}, {r.scoring}")
        e = np.sort(r.errors_deg)
        at = np.unique(np.linspace(0, len(e) - 1, min(len(e), 2000)).round().astype(int))  # 2,000 points draw the curve
        ax_cdf.plot(e[at], (at + 1) / len(e), color=c, lw=1.3, ls=styles[r.kind])
    ax_t.set(xlabel="reference time [s] (breaks: unscored spans)", ylabel=f"{component} error [deg]",
             title=f"{recording}: {component} error over time")
    # the legend under the panel, in columns: at its side, seven runs' names took a third of the width
    ax_t.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=8, frameon=False, ncols=min(len(mine), 3))
    box = ax_box.boxplot([r.errors_deg for r in mine], whis=(5, 95), showfliers=False, patch_artist=True, widths=0.6,
                         medianprops={"color": "black"})
    for k, patch in enumerate(box["boxes"]):
        patch.set(facecolor=colours[k], alpha=0.5, hatch=hatches[mine[k].kind])
    # names wrapped under their box, not slanted: a long merged name ran off the figure's left edge
    ax_box.set_xticks(range(1, len(mine) + 1), [_wrap(n, max(8, 60 // len(mine))) for n in names], fontsize=7)
    ax_box.set(ylabel=f"{component} error [deg]", title="per-sample errors")
    ax_box.set_xlabel("box: quartiles and median; whiskers: 5th and 95th percentiles", fontsize=8)
    ax_cdf.set_xscale("log")
    ax_cdf.set(xlabel=f"{component} error [deg] (log)", ylabel="fraction of samples at or below", ylim=(0, 1.01), title="empirical CDF")
    ax_cdf.grid(True, which="both", alpha=0.3)
    written = save_figure(fig, path_stem.parent, path_stem.name, overwrite=overwrite, tight=False)
    plt.close(fig)
    return written


def _envelope(t: np.ndarray, e: np.ndarray, bins: int = 1500) -> tuple[np.ndarray, np.ndarray]:
    """A long series as its least and largest value in each of about ``bins`` runs of samples, in time order, and a
    NaN in each hole of its stamps (a step over three times the median: an unscored span, drawn as a break): what a
    panel's pixels show of it, every peak kept, drawn in a fraction of the time (a 3-minute recording at 286 Hz is
    50,000 samples per run)."""
    n = len(t)
    if n < 3:
        return t, e
    cuts = np.flatnonzero(np.diff(t) > 3.0 * np.median(np.diff(t))) + 1
    ts, es = [], []
    for a, b in itertools.pairwise([0, *cuts, n]):
        seg_t, seg_e = t[a:b], e[a:b]
        k = max(1, round(bins * (b - a) / n))
        if b - a > 2 * k:
            edges = np.linspace(0, b - a, k + 1).astype(int)
            i_lo = np.array([x + int(np.argmin(seg_e[x:y])) for x, y in itertools.pairwise(edges)])
            i_hi = np.array([x + int(np.argmax(seg_e[x:y])) for x, y in itertools.pairwise(edges)])
            idx = np.stack([np.minimum(i_lo, i_hi), np.maximum(i_lo, i_hi)], axis=1).ravel()  # each run's two, in time order
            seg_t, seg_e = seg_t[idx], seg_e[idx]
        ts += [seg_t, [np.nan]]
        es += [seg_e, [np.nan]]
    return np.concatenate(ts[:-1]), np.concatenate(es[:-1])


def _wrap(name: str, width: int) -> str:
    """``name`` on lines of about ``width`` characters, broken after a space, an underscore or a hyphen (a run's name is
    often one long word of underscores), never inside a word."""
    import re

    lines, line = [], ""
    for piece in re.findall(r"[^ _-]+[ _-]*|[ _-]+", name):
        if line and len(line) + len(piece.rstrip()) > width:
            lines.append(line.rstrip())
            line = ""
        line += piece
    return "\n".join([*lines, line.rstrip()])


def write_outputs(doc: dict[str, Any], runs: Sequence[Run], out: Path, *, overwrite: bool) -> list[Path]:
    """``compare.md``, ``compare.csv``, ``compare.tex``, ``compare.json``, a figure per recording
    (``figures/<recording>.png|pdf``) and, across recordings, ``aggregate.csv`` and a bar chart per kind of scoring
    (``figures/aggregate_<kind>.png|pdf``) in the folder ``out``, written into a fresh folder that replaces ``out``
    when complete (an existing ``out`` needs ``overwrite`` and a compare.json)."""
    import re

    from imubench.io.results import new_folder, write_csv, write_json, write_text

    with new_folder(out, overwrite=overwrite, marker="compare.json") as tmp:
        write_text(markdown(doc) + "\n", tmp / "compare.md")
        header, rows = table_rows(doc)
        write_csv(rows, tmp / "compare.csv", header=header)
        write_text(latex(doc), tmp / "compare.tex")
        write_json(doc, tmp / "compare.json")
        (tmp / "figures").mkdir()
        from imubench.report import aggregate

        if doc.get("aggregates"):
            header, rows = aggregate.table(doc["aggregates"])
            write_csv(rows, tmp / "aggregate.csv", header=header)
        figures = []
        for agg in doc.get("aggregates") or []:
            title = f"{KINDS[agg['kind']]} scores over {len(agg['recordings'])} recordings: mean {agg['component']} RMSE per group"
            figures += aggregate.draw(agg, title, tmp / "figures" / f"aggregate_{agg['kind']}", overwrite=False)
        for rec in doc["recordings"]:
            stem = re.sub(r"[^A-Za-z0-9._-]+", "_", rec["recording"]).strip("_") or "recording"
            figures += draw([r for r in runs if r.recording == rec["recording"]], rec["recording"], tmp / "figures" / stem, overwrite=False,
                            component=doc.get("component", "total"))
    return [out / p.relative_to(tmp) for p in figures]
