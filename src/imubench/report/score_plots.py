"""Figures of one ``imubench score`` run (its plot folder; :func:`plot_score` from Python), per device:

* ``NAME_attitude``: roll, pitch and yaw of the reference and the aligned device over time (the PDF zooms);
* ``NAME_errors``: the total, heading and inclination errors over time;
* ``NAME_distribution``: the distribution of the total error, with its RMS, median and 95th percentile;
* ``NAME_sync`` (an estimated alignment): the rate magnitudes' cross-correlation against the clock
  offset, the clock windows' offsets against time with the fitted clock line (a drift held at 0 drawn
  as held), and for GA+DTW the warp path's departure from the clock line.

Each as PNG and PDF, written whole.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from imubench.core import rotations as rot
from imubench.pipeline import ScoreResult, per_sample_errors

COLOURS = {"reference": "#222222", "device": "#d62728", "total": "#1f77b4", "heading": "#ff7f0e", "inclination": "#9467bd"}


def _save(fig: Any, out: Path, stem: str, overwrite: bool) -> list[str]:
    from imubench.report.save import save_figure

    return [p.name for p in save_figure(fig, out, stem, overwrite=overwrite)]


def _euler_deg(q: np.ndarray, unwrap: bool = False) -> np.ndarray:
    """Roll, pitch, yaw (ZYX) in degrees, in (-180, 180] (or roll and yaw unwrapped, ``unwrap``)."""
    ypr = rot.to_euler_zyx(q)
    if unwrap:
        for k in (0, 2):
            ypr[:, k] = np.unwrap(ypr[:, k])
    else:
        ypr = np.where(ypr <= -np.pi, ypr + 2 * np.pi, ypr)
    return np.degrees(ypr[:, ::-1])


def _broken(t: np.ndarray, angle_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``t`` and a wrapped angle with a NaN where it wraps: a turn through 180 deg is not drawn as a line across."""
    cut = np.flatnonzero(np.abs(np.diff(angle_deg)) > 180.0) + 1
    return np.insert(np.asarray(t, float), cut, np.nan), np.insert(angle_deg, cut, np.nan)


def plot_score(result: ScoreResult, out: str | Path, *, overwrite: bool = False, unwrap: bool = False) -> list[str]:
    """Write the figures of ``result`` (see the module) into the folder ``out`` (created); returns the file names.
    The attitude's angles are drawn in (-180, 180] deg, or with roll and yaw unwrapped (``unwrap``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cols = per_sample_errors(result)
    ref = result.reference
    written: list[str] = []
    for name, dev in result.devices.items():
        if dev.status != "ok":
            continue
        aligned = dev.alignment.apply(dev.attitude, ref) if dev.alignment is not None else dev.attitude
        fig, axes = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
        e_ref, e_dev = _euler_deg(ref.q_wxyz, unwrap), _euler_deg(aligned.q_wxyz, unwrap)
        for k, (ax, axis) in enumerate(zip(axes, ("roll", "pitch", "yaw"))):
            ax.plot(*_broken(ref.t_s, e_ref[:, k]), color=COLOURS["reference"], lw=1.0, label=f"reference ({ref.source.rsplit('/', 1)[-1]})")
            ax.plot(*_broken(aligned.t_s, e_dev[:, k]), color=COLOURS["device"], lw=0.8, ls="--", label=f"{name}, aligned")
            ax.set_ylabel(f"{axis} (deg)")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.02), ncol=2, frameon=False)
        axes[-1].set_xlabel("time (s, reference clock)")
        axes[0].set_title(f"{name}: attitude of the reference and the aligned device ({result.align})", pad=24)
        written += _save(fig, out, f"{name}_attitude", overwrite)
        plt.close(fig)

        mine = (cols["device"] == name) & (cols["scored"] == 1)
        t = cols["t_s"][mine]
        fig, ax = plt.subplots(figsize=(11, 3.8))
        for metric in ("heading", "inclination", "total"):  # the total (never below either) on top, thinner
            ax.plot(t, cols[f"{metric}_err_deg"][mine], lw=0.6 if metric == "total" else 0.9, color=COLOURS[metric], label=metric)
        ax.set_xlabel("time (s, reference clock)")
        ax.set_ylabel("error (deg)")
        ax.set_title(f"{name}: error over time (RMS total {dev.errors.total_rmse_deg:.3f} deg over {dev.errors.n_samples} samples)")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        written += _save(fig, out, f"{name}_errors", overwrite)
        plt.close(fig)

        total = cols["total_err_deg"][mine]
        st = dev.errors.total_stats
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.hist(total, bins=60, color=COLOURS["total"], alpha=0.8)
        ax.set_yscale("log")  # the tail shows: a few samples far out are the ones that matter
        for value, label, ls in ((dev.errors.total_rmse_deg, "RMS", "-"), (st.median, "median", "--"), (st.p95, "95th percentile", ":")):
            ax.axvline(value, color="k", ls=ls, lw=1.2, label=f"{label} {value:.3f} deg")
        ax.set_xlabel("total error (deg)")
        ax.set_ylabel("samples (log)")
        ax.set_title(f"{name}: distribution of the total error")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        written += _save(fig, out, f"{name}_distribution", overwrite)
        plt.close(fig)

        al = dev.alignment
        if al is not None and al.method not in ("truth", "none"):
            written += _sync_figure(plt, name, dev, ref, out, overwrite)
    return written


def _sync_figure(plt: Any, name: str, dev: Any, ref: Any, out: Path, overwrite: bool) -> list[str]:
    al = dev.alignment
    windows = np.array(al.diagnostics.get("clock_window_offsets") or [], dtype=float).reshape(-1, 2)
    warp = dev.details if hasattr(dev.details, "path_t_ref_s") else None
    correlation = al.curves.get("rate_correlation")  # what the fit measured (a saved or held alignment has none)
    panels = 1 + (correlation is not None) + (warp is not None)
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 3.8), squeeze=False)
    axes = list(axes[0])
    if correlation is not None:
        ax = axes.pop(0)
        shown = np.isfinite(correlation["ncc"])
        ax.plot(correlation["offsets_s"][shown], correlation["ncc"][shown], color=COLOURS["total"], lw=0.9)
        ax.axvline(al.offset_s, color=COLOURS["device"], ls="--", lw=1.0, label=f"clock offset {al.offset_s:+.4f} s")
        ax.set_xlabel("clock offset t_ref - t_dev (s)")
        ax.set_ylabel("normalised cross-correlation")
        ax.set_title("rate magnitudes" + (" (gyro)" if al.method in ("physics", "rig") else ""))
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.2), frameon=False)
    ax = axes.pop(0)
    t_dev = dev.attitude.t_s
    span = np.array([t_dev[0], t_dev[-1]])
    held = not al.diagnostics.get("drift_identifiable", True)
    line_label = "clock line, drift held at 0 (not identifiable)" if held else f"clock line, drift {al.drift_ppm:+.1f} ppm"
    ax.plot(span, al.drift_ppm * 1e-3 * span, color=COLOURS["device"], lw=1.2, ls=":" if held else "-", label=line_label)
    if len(windows):
        ax.plot(windows[:, 0], (windows[:, 1] - al.offset_s) * 1e3, "o", color=COLOURS["total"], label="clock windows")
    ax.set_xlabel("device time (s)")
    ax.set_ylabel(f"t_ref - t_dev - ({al.offset_s:+.4f} s), ms")
    ax.set_title(f"clock ({al.method})")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.2), frameon=False)
    if warp is not None:
        ax = axes.pop(0)
        line = al.reference_time(warp.path_t_dev_s)
        ax.plot(warp.path_t_ref_s, (warp.path_t_ref_s - line) * 1e3, color=COLOURS["total"], lw=0.8)
        ax.set_xlabel("reference time (s)")
        ax.set_ylabel("warp path - clock line (ms)")
        ax.set_title("GA+DTW warp path")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{name}: synchronisation", y=1.02)
    fig.tight_layout()
    names = _save(fig, out, f"{name}_sync", overwrite)
    plt.close(fig)
    return names
