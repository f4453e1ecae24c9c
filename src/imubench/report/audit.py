"""The files of ``imubench audit``: ``audit.json``, ``audit.csv``, ``audit.md`` and the figure ``audit.png``/``.pdf``
(each parameter's deviation from the dataset's claim per recording, with its 1-sigma)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from imubench.pipeline import Audit
from imubench.pipeline import audit_rows as table_rows

PARAMETERS = (("offset", "clock offset t_ref - t_dev"), ("drift", "clock drift"), ("q_body", "q_body: angle from the identity"),
              ("north", "north: the field's heading against the claim"))
UNITS = {"offset": "ms", "drift": "ppm", "q_body": "deg", "north": "deg"}
VERDICT_COLOURS = {"agrees": "#2ca02c", "differs": "#d62728", "not identified": "#7f7f7f"}


def markdown(result: Audit) -> str:
    """The audit as a Markdown table (one row per recording), with the finding across recordings."""
    lines = ["| recording | " + " | ".join(name for name, _ in PARAMETERS) + " |", "| --- |" + " --- |" * len(PARAMETERS)]
    for r in result.recordings:
        cells = []
        for name, _ in PARAMETERS:
            p = r[name]
            value = "-" if not math.isfinite(p.deviation) else f"{p.deviation:+.2f}"
            sigma = f" +- {p.sigma:.2f}" if math.isfinite(p.sigma) else ""
            why = f" ({p.reason})" if p.reason else ""
            cells.append(f"{value}{sigma} {p.unit}: {p.verdict}{why}")
        lines.append(f"| {r.name} | " + " | ".join(cells) + " |")
    lines.append("")
    for name, s in result.summary().items():
        lines.append(f"- {name}: {s['mean']:+.3f} +- {s['sigma']:.3f} {s['unit']} (weighted mean over {s['recordings']} recording(s), "
                     f"spread {s['spread']:.3f}); the dataset's claim differs on {s['differs']}")
    return "\n".join(lines) + "\n"


def plot(result: Audit, out: Path, *, overwrite: bool = False) -> list[str]:
    """``audit.png`` and ``audit.pdf`` in ``out``: four panels, each parameter's deviation per recording (1-sigma
    bars, coloured by verdict; a parameter not identified drawn hollow at its value), the claim at 0."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from imubench.report.save import save_figure

    names = [r.name for r in result.recordings]
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True)
    summary = result.summary()
    for ax, (name, label) in zip(axes.ravel(), PARAMETERS):
        ax.axhline(0.0, color="k", lw=1.0, label="the dataset's claim")
        for x, r in enumerate(result.recordings):
            p = r[name]
            if not math.isfinite(p.deviation):
                continue
            colour = VERDICT_COLOURS[p.verdict]
            if math.isfinite(p.sigma):
                ax.errorbar(x, p.deviation, yerr=p.sigma, fmt="o", color=colour, capsize=4, ms=6)
            else:
                ax.plot(x, p.deviation, "o", mfc="none", mec=colour, ms=8)
        if name in summary:
            s = summary[name]
            ax.axhline(s["mean"], color="#1f77b4", ls="--", lw=1.0, label=f"weighted mean {s['mean']:+.2f} {s['unit']}")
        if name == "offset":
            ax.axhline(-1000.0 / 240.0, color="#9467bd", ls=":", lw=1.2, label="-1/240 s (half a 120 Hz frame)")
        ax.set_title(label, fontsize=10)
        ax.set_ylabel(f"deviation ({UNITS[name]})")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
        ax.margins(x=0.15)
    for ax in axes[-1]:
        ax.set_xticks(range(len(names)), names, rotation=25, ha="right", fontsize=8)
        ax.set_xlabel("recording")
    verdicts = [plt.Line2D([], [], marker="o", ls="", color=c, label=v) for v, c in VERDICT_COLOURS.items() if v != "not identified"]
    verdicts.append(plt.Line2D([], [], marker="o", ls="", mfc="none", mec="#7f7f7f", label="not identified: its value, no bar"))
    fig.legend(handles=verdicts, loc="lower center", ncol=3, fontsize=9, frameon=False, bbox_to_anchor=(0.5, -0.04))
    fig.suptitle("imubench audit: physics from the raw sensors against the dataset's own synchronisation and alignment "
                 "(points: deviation per recording, bars: 1-sigma)", fontsize=10)
    fig.tight_layout()
    written = [p.name for p in save_figure(fig, out, "audit", overwrite=overwrite)]
    plt.close(fig)
    return written


def write(result: Audit, out: str | Path, *, overwrite: bool = False) -> list[str]:
    """Every file of the audit into the folder ``out`` (created); returns their names."""
    from imubench.io.results import write_columns, write_json, write_text

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = table_rows(result)
    columns: dict[str, Any] = {key: [row[key] for row in rows] for key in rows[0]} if rows else {}
    write_json(result.as_dict(), out / "audit.json", overwrite=overwrite)
    write_columns(columns, out / "audit.csv", overwrite=overwrite)
    write_text(markdown(result), out / "audit.md", overwrite=overwrite)
    return ["audit.json", "audit.csv", "audit.md", *plot(result, out, overwrite=overwrite)]
