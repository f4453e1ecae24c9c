"""A batch's results grouped by recording (or simulated trial): one summary table and one comparison
figure per group, in the spirit of BROAD's evaluation (``summary.md``, ``figures/<group>.png|pdf``)."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

#: The metrics of the summary tables, degrees.
METRICS = ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg")
#: The kinds of score (:func:`imubench.sync.methods.scoring_kind`), in the summary's order, with their headings.
KINDS = {"absolute": "Absolute scores (nothing fitted to the output)", "fitted": "Fitted scores (they absorb the mean error)",
         "given": "As given (no alignment: the files say they are aligned)", "truth": "With the simulation's true alignment"}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "group"


def _variant(row: Any) -> str:
    if row["estimator"] == "-":  # a device scored on its own attitude: no estimator ran on it
        return f"own attitude, {row['method']}, {row['device']}"
    params = "" if row["params"] in ("{}", None) else f" {row['params']}"
    return f"{row['estimator']}{params}, {row['method']}, {row['device']}"


def summarise(table: Any, group_of: Callable[[dict[str, Any]], str]) -> dict[str, Any]:
    """Per group (``group_of(row)``: the batch runner's :func:`imubench.experiments.batch.group_of`), per variant (estimator
    and parameters, method, device): its kind of score (:func:`imubench.sync.methods.scoring_kind`), the mean
    and the standard deviation over its jobs (seeds) of each metric, the jobs, and the failures with their
    reasons (``errors``: seed or job -> message)."""
    from imubench.pipeline import scoring_kind

    groups: dict[str, Any] = {}
    for row in table.to_dict("records"):
        g = groups.setdefault(group_of(row), {})
        v = g.setdefault(_variant(row) if isinstance(row.get("device"), str) else f"{row['estimator']}, {row['method']}",
                         {"values": [], "failed": 0, "errors": [], "kind": scoring_kind(str(row["method"]))})
        if row.get("error") is None or (isinstance(row.get("error"), float) and np.isnan(row["error"])):
            v["values"].append([row[m] for m in METRICS])
        else:
            v["failed"] += 1
            seed = row.get("seed")
            where = f"seed {int(seed)}" if isinstance(seed, (int, float)) and not np.isnan(seed) else f"job {row.get('job')}"
            v["errors"].append(f"{where}: {row['error']}")
    out = {}
    for name, variants in groups.items():
        out[name] = {}
        for variant, v in variants.items():
            vals = np.array(v["values"], dtype=float).reshape(-1, len(METRICS))
            out[name][variant] = {"n": len(vals), "failed": v["failed"], "errors": v["errors"], "kind": v["kind"],
                                  "mean": vals.mean(axis=0) if len(vals) else np.full(len(METRICS), np.nan),
                                  "std": vals.std(axis=0, ddof=1) if len(vals) > 1 else np.full(len(METRICS), np.nan)}
    return out


def write_summary(table: Any, out: Path, group_of: Callable[[dict[str, Any]], str]) -> None:
    """``summary.md`` (a table per group of :func:`summarise`) and ``figures/<group>.png`` and ``.pdf`` (the variants' total, heading and
    inclination RMSE side by side, with the spread over seeds), each written whole."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from imubench.io.results import write_text
    from imubench.report.save import save_figure

    groups = summarise(table, group_of)
    lines = ["# Batch summary", "", "Mean over the jobs of each variant (seeds of a simulated trial; one job for a recording), "
             "+- the standard deviation where there are several; RMS errors in degrees (BROAD's total, heading, inclination). "
             "Fitted scores (the rotations fitted to the estimator's output: they absorb its mean error) and absolute ones "
             "(physics, a rig: nothing fitted) are ranked apart; failed jobs are listed with their reasons.", ""]
    figures = Path(out) / "figures"
    figures.mkdir(exist_ok=True)
    for name, variants in groups.items():
        lines += [f"## {name}", ""]
        ordered = sorted(variants.items(), key=lambda kv: (list(KINDS).index(kv[1]["kind"]), np.nan_to_num(kv[1]["mean"][0], nan=np.inf),
                                                           kv[0]))  # by kind, best first
        for kind, title in KINDS.items():
            mine = [(variant, v) for variant, v in ordered if v["kind"] == kind]
            if not mine:
                continue
            lines += [f"{title}:", "", "| estimator, method, device | jobs | failed | total | heading | inclination |",
                      "| --- | --- | --- | --- | --- | --- |"]
            for variant, v in mine:
                cells = [("-" if np.isnan(m) else f"{m:.3f}" + ("" if np.isnan(s) else f" +- {s:.3f}")) for m, s in zip(v["mean"], v["std"])]
                lines.append(f"| {variant} | {v['n']} | {v['failed']} | " + " | ".join(cells) + " |")
            lines.append("")
        failures = [f"- {variant}, {e}" for variant, v in ordered for e in v["errors"]]
        if failures:
            lines += ["Failed jobs:", "", *failures, ""]
        stem = _slug(name)
        shown = [(k, v) for k, v in ordered if v["n"]]
        if not shown:
            continue
        lines += [f"![{name}](figures/{stem}.png)", ""]
        labels = [f"{k} ({v['kind']})" for k, v in shown]
        y = np.arange(len(shown))
        fig, ax = plt.subplots(figsize=(8.0, 1.2 + 0.55 * len(shown) * 1.0))
        height = 0.26
        for j, (metric, colour) in enumerate(zip(("total", "heading", "inclination"), ("#1f77b4", "#ff7f0e", "#2ca02c"))):
            means = [v["mean"][j] for _, v in shown]
            stds = [0.0 if np.isnan(v["std"][j]) else v["std"][j] for _, v in shown]
            bars = ax.barh(y + (j - 1) * height, means, height, xerr=stds if any(stds) else None, color=colour, label=metric, capsize=3)
            for bar, (_, v) in zip(bars, shown):
                if v["kind"] != "fitted":
                    bar.set_hatch("//")
        ax.set_yticks(y, labels)
        ax.invert_yaxis()
        several = any(v["n"] > 1 for _, v in shown)
        ax.set_xlabel("RMS error (deg); bars: " + ("the mean over the variant's jobs, whiskers: their standard deviation" if several
                                                   else "each variant's job")
                      + ("; hatched: absolute (nothing fitted)" if any(v["kind"] != "fitted" for _, v in shown) else ""))
        ax.set_title(f"{name}: errors by estimator, method and device")
        ax.grid(axis="x", alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        save_figure(fig, figures, stem, overwrite=True)
        plt.close(fig)
    write_text("\n".join(lines) + "\n", Path(out) / "summary.md", overwrite=True)
