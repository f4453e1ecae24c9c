"""What ``imubench score`` prints: the device table (rich, plain text or CSV) and the lines under it, or the result as JSON."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from imubench.io.results import json_text
from imubench.pipeline import ScoreResult


def _deg(value: float) -> str:
    """A degree value for the table; an undefined one (NaN) as "-"."""
    return "-" if math.isnan(value) else f"{value:.3f}"


def _axis_angle(q: Any) -> str:
    """A rotation for a person: its angle and axis."""
    from imubench.core import rotations as rot

    v = rot.to_rotvec(np.asarray(q, float)[None])[0]
    angle = float(np.linalg.norm(v))
    axis = v / angle if angle > 0 else np.array([0.0, 0.0, 1.0])
    return f"{np.degrees(angle):.2f} deg about [{axis[0]:+.3f}, {axis[1]:+.3f}, {axis[2]:+.3f}]"


def score_rows(result: ScoreResult) -> tuple[list[str], list[list[str]]]:
    """The device table: its header and one row of cells per device ("-": undefined; "failed": no score)."""
    with_truth = result.align != "truth" and any(d.true_errors is not None for d in result.devices.values())
    with_absolute = any(d.absolute is not None and d.absolute.errors is not None for d in result.devices.values())
    cols = (["device", "roll", "pitch", "yaw", "total", "heading", "inclination", "samples"] + (["absolute total"] if with_absolute else [])
            + (["true total"] if with_truth else []))
    rows = []
    for name, dev in result.devices.items():
        e = dev.errors
        if dev.status != "ok":
            rows.append([name, "failed", *["-"] * 5, str(e.n_samples), *(["-"] if with_absolute else []), *(["-"] if with_truth else [])])
            continue
        rows.append([
            name,
            *(_deg(v) for v in (e.rms_roll_deg, e.rms_pitch_deg, e.rms_yaw_deg, e.total_rmse_deg, e.heading_rmse_deg, e.inclination_rmse_deg)),
            str(e.n_samples),
            *([_deg(dev.absolute.errors.total_rmse_deg) if dev.absolute is not None and dev.absolute.errors is not None else "-"]
              if with_absolute else []),
            *([f"{dev.true_errors.total_rmse_deg:.3f}" if dev.true_errors else "-"] if with_truth else []),
        ])
    return cols, rows


#: ``score --format csv``'s columns: always the same, numbers only in the numeric ones (empty: undefined or no score).
CSV_COLUMNS = ("device", "status", "roll_deg", "pitch_deg", "yaw_deg", "total_deg", "heading_deg", "inclination_deg", "samples",
               "absolute_total_deg", "absolute_method", "true_total_deg", "failure", "flags", "health")


def csv_rows(result: ScoreResult) -> list[list[object]]:
    """The device table for ``--format csv``: a row per device with its status, why it failed, the alignment's flags
    and the data-health checks that found something in its streams or the reference's (``;``-separated)."""
    def num(value: Any) -> object:
        return "" if value is None or (isinstance(value, float) and math.isnan(value)) else value

    rows: list[list[object]] = []
    for name, dev in result.devices.items():
        e, al, ok = dev.errors, dev.alignment, dev.status == "ok"
        values = (e.rms_roll_deg, e.rms_pitch_deg, e.rms_yaw_deg, e.total_rmse_deg, e.heading_rmse_deg, e.inclination_rmse_deg)
        absolute = dev.absolute
        absolute_total = absolute.errors.total_rmse_deg if absolute is not None and absolute.errors is not None else None
        health = sorted({f.check for f in result.health if f.stream in ("reference", name, f"{name} (raw)")})
        rows.append([name, dev.status, *(num(v) if ok else "" for v in values), e.n_samples,
                     num(absolute_total) if ok else "", (absolute.method if absolute is not None else None) or "",
                     num(dev.true_errors.total_rmse_deg) if ok and dev.true_errors else "",
                     "; ".join(al.failure) if al is not None else "", "; ".join(f.split(":")[0] for f in al.flags) if al is not None else "",
                     "; ".join(health)])
    return rows


#: ``score --format``: a rich table (a terminal's default), plain text (a pipe's: no box drawing, no
#: wrapping), the device table as CSV, or the whole result as JSON (docs/results.md).
FORMATS = ("table", "plain", "csv", "json")


def print_score(result: ScoreResult, fmt: str = "table") -> None:
    import csv

    from rich import box
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    cols, rows = score_rows(result)
    with_absolute, with_truth = "absolute total" in cols, "true total" in cols
    if fmt == "json":
        print(json_text(result.as_dict()))
        return
    if fmt == "csv":
        writer = csv.writer(sys.stdout, lineterminator="\n")
        writer.writerow(CSV_COLUMNS)
        writer.writerows(csv_rows(result))
        return
    plain = fmt == "plain"
    table = Table(title=f"imubench score (method={result.align}, mask={result.mask or 'all'})", box=None if plain else box.HEAVY_HEAD,
                  title_justify="left" if plain else "center")
    for col in cols:
        table.add_column(col, justify="left" if col == "device" else "right", no_wrap=True)
    for row in rows:
        table.add_row(*(f"[red]{c}[/red]" if row[1] == "failed" and not plain and k < 2 else c for k, c in enumerate(row)))
    # plain: no colour, no wrapping (a log keeps each line whole); a table: the terminal's width, or the table's own if
    # that is wider (a cell is never cut short: the terminal wraps the line instead)
    needed = sum(max(len(c), *(len(r[k]) for r in rows)) + 3 for k, c in enumerate(cols)) + 1
    console = Console(soft_wrap=True, no_color=True, highlight=False, width=10_000) if plain else Console()
    if not plain and console.width < needed:
        console = Console(width=needed)
    est = (result.provenance or {}).get("estimator")
    if est:
        params = ", ".join(f"{k}={v}" for k, v in est["params"].items()) or "defaults"
        console.print(f"estimator {est['name']} ({params}) on the raw device(s) {', '.join(est['devices'])}", highlight=False)
    console.print(table)
    console.print("RMS errors in degrees: roll/pitch/yaw as the paper's Tables III-VI; total/heading/inclination as BROAD.")
    for name, dev in result.devices.items():
        st = dev.errors.total_stats
        if st is not None and dev.status == "ok":
            console.print(f"{name}: total error mean {st.mean:.3f}, std {st.std:.3f}, median {st.median:.3f}, p95 {st.p95:.3f}, "
                          f"min {st.min:.3f}, max {st.max:.3f} deg", highlight=False)
            over_time = [f"{r.window} {r.stats.rmse:.3f} ({r.n_pairs} pairs)" for r in dev.errors.relative if r.n_pairs]
            drift = dev.errors.heading_drift
            if drift is not None and math.isfinite(drift.rate_deg_per_min):
                lo, hi = drift.ci_deg_per_min
                interval = f" [{lo:+.3f}, {hi:+.3f}]" if math.isfinite(lo) else ""
                over_time.append(f"heading drift {drift.rate_deg_per_min:+.3f}{interval} deg/min")
            if over_time:
                console.print(f"{name}: relative error RMS over " + ", ".join(over_time), highlight=False)
            st_ = dev.errors.settling
            if st_ is not None:
                if st_.convergence_s is None:
                    settle = f"never settles under {st_.threshold_deg:g} deg for {st_.hold_s:g} s"
                else:
                    settle = f"settles under {st_.threshold_deg:g} deg after {st_.convergence_s:.2f} s"
                    gone = [f"at {x.start_s:.2f} s for " + (f"{x.recovery_s:.2f} s" if x.recovery_s is not None else "the rest")
                            for x in st_.excursions]
                    settle += f"; {len(gone)} excursion(s) over it: " + ", ".join(gone[:3]) + (" ..." if len(gone) > 3 else "") if gone else ""
                console.print(f"{name}: total error {settle}", highlight=False)
            nees = dev.errors.consistency
            if nees is not None:
                lo, hi = nees.ci
                interval = f" [{lo:.2f}, {hi:.2f}]" if math.isfinite(lo) else ""
                console.print(f"{name}: NEES of its stated attitude covariance, mean {nees.mean_nees:.2f}{interval} (3 if the covariance "
                              f"is right): {nees.verdict}; {nees.fraction_outside:.0%} of samples outside the chi-square 95 % bounds",
                              highlight=False)
            if dev.errors.at_rest is not None and dev.errors.moving is not None:
                split = [f"{what} {st.rmse:.3f} deg RMS ({n} samples)" for what, (n, st) in
                         (("at rest", dev.errors.at_rest), ("moving", dev.errors.moving)) if n]
                console.print(f"{name}: total error " + ", ".join(split) + " (the reference turning under or over 0.1 rad/s)",
                              highlight=False)
    if any(math.isnan(e.errors.rms_roll_deg) for e in result.devices.values()):
        console.print("roll/pitch/yaw \"-\": not defined, a single-axis motion splits one rotation arbitrarily between the frames.")
    if with_absolute:
        console.print("absolute total: the same device aligned by physics or a rig, nothing fitted to its output: its whole error.")
    if with_truth:
        console.print("true total: the same device scored with the simulation's true clock and alignment.")
    for name, dev in result.devices.items():
        al = dev.alignment
        if dev.frame_conversion:
            console.print(f"{name}: {escape(dev.frame_conversion)}", highlight=False)
        if al is None or al.method == "truth":
            continue
        unc = al.uncertainty
        t0, at_start = dev.offset_at_start() or (0.0, al.offset_s)
        offset = (f"{al.offset_s:+.4f} s" if abs(t0) < 1e6  # an epoch clock: the offset at the first sample, not in 1970
                  else f"{at_start * 1e3:+.2f} ms at the device's first sample (t = {t0:.3f} s)")
        line = (f"{name}: offset {offset} (+-{unc.get('offset_s', float('nan')) * 1e3:.2f} ms), "
                f"drift {al.drift_ppm:+.1f} ppm (+-{unc.get('drift_ppm', float('nan')):.1f}), {al.runtime_s:.2f} s")
        line += f"; q_world {_axis_angle(al.q_world)}, q_body {_axis_angle(al.q_body)}"
        if dev.truth_error is not None:
            te = dev.truth_error
            line += f"; vs truth: world {te.world_deg:.3f} deg, body {te.body_deg:.3f} deg, offset {te.offset_ms:+.2f} ms, drift {te.drift_ppm:+.1f} ppm"
        console.print(line)
        if al.diagnostics.get("latency_declared"):
            gyr = "/".join(f"{v * 1e3:.1f}" for v in al.diagnostics["latency_s"]["gyr"])
            console.print(f"  {name}: declared sensor latency taken out of the clock: gyro {gyr} ms")
        for flag in al.flags:
            console.print(f"  {name}: {escape(flag)}")
        if dev.cross_validation is not None:
            cv = dev.cross_validation
            spans = ", ".join(f"{a:g}:{b:g}" for a, b in cv.fit_on_s)
            console.print(f"  {name}: fitted on {spans} s: total {cv.in_sample.total_rmse_deg:.3f} deg there (in-sample), "
                          f"{cv.held_out.total_rmse_deg:.3f} deg on the rest (held out)", highlight=False)
        for reason in al.failure:
            console.print(f"  [red]{name}: alignment failed: {escape(reason)}[/red]", highlight=False)
        if al.status != "ok":
            console.print(f"  [red]{name}: not scored; its errors ({dev.errors.total_rmse_deg:.2f} deg total) are kept in the JSON "
                          "only as \"unreliable\"[/red]", highlight=False)
        a = dev.absolute
        if a is not None and a.errors is not None:
            console.print(f"  {name}: the fit absorbed a mean error of {a.absorbed_mean_error_deg:.2f} deg: absolute ({a.method}) "
                          f"total {a.errors.total_rmse_deg:.3f} deg, {a.absorbed_total_deg:+.3f} deg on the fitted score")
        elif a is not None:
            console.print(f"  {name}: no absolute score ({a.method or 'attitude only'}): {escape(a.unavailable or '')}")
    if result.health:
        console.print("[yellow]data health:[/yellow]", highlight=False)
        for finding in result.health:
            console.print(f"  [yellow]{escape(finding.line())}[/yellow]", highlight=False)
        if any(f.maskable and not f.masked for f in result.health):
            console.print("  [maskable]: --mask-unhealthy leaves its spans out of the fit and the score", markup=False, highlight=False)
    for text in result.attribution:
        console.print(f"Data: {escape(text)}")
