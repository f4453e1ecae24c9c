"""Figures of ``imubench paper`` (matplotlib, PNG and PDF): the paper's Fig. 6, 10 and 11, errors
over time, and the clocks found against the true ones."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from imubench.core import rotations as rot


def _save(fig, out: Path, stem: str, overwrite: bool) -> str:
    from imubench.report.save import save_figure

    return save_figure(fig, out, stem, overwrite=overwrite)[0].name


def _aligned_euler(run, device: str, method: str) -> tuple[np.ndarray, np.ndarray]:
    """The device's aligned attitude at its own samples: times (reference clock) and ZYX Euler angles, degrees."""
    scored = run.device(device, method)
    aligned = scored.alignment.apply(scored.attitude, run.reference)
    return aligned.t_s, np.degrees(rot.to_euler_zyx(aligned.q_wxyz))


def draw_all(runs: list[Any], methods: tuple[str, ...], out: Path, *, overwrite: bool = False) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs: dict[str, str] = {}
    first = {t: next(r for r in runs if r.trial == t) for t in ("A", "B", "C", "D")}
    m0 = "rig"  # the absolute alignment: nothing fitted to the devices' output
    colors = {"Vicon": "k", "WB-3": "tab:blue", "InertiaCube3": "tab:orange"}

    # Fig. 6: sample-interval histograms
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
    for ax, (name, iv) in zip(axes, (("WB-3", first["A"].wb3_intervals_s), ("InertiaCube3", first["A"].ic3_intervals_s))):
        ms = iv * 1e3
        bins = np.arange(0, 165, 5) - 2.5
        ax.hist(ms, bins=bins, weights=np.full(len(ms), 100.0 / len(ms)), color=colors[name])
        ax.set(title=f"{name} (trial A)", xlabel="sample interval [ms]", xlim=(0, 160))
        ax.text(0.97, 0.9, f"{np.mean(np.abs(ms - np.median(ms)) < 2.5) * 100:.0f} % at {np.median(ms):.0f} ms\n"
                f"{np.mean(ms > 80) * 100:.0f} % over 80 ms", transform=ax.transAxes, ha="right", va="top")
    axes[0].set_ylabel("share of samples [%]")
    figs["Sample intervals (the paper's Fig. 6)"] = _save(fig, out, "fig06_sample_intervals", overwrite)
    plt.close(fig)

    # Fig. 10: roll and pitch in trial B, 0-12 s
    run = first["B"]
    ref_e = np.degrees(rot.to_euler_zyx(run.reference.q_wxyz))
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for k, (ax, axis) in enumerate(zip(axes, ("roll", "pitch"))):
        col = 2 if axis == "roll" else 1
        sel = run.reference.t_s <= 12
        ax.plot(run.reference.t_s[sel], ref_e[sel, col], color=colors["Vicon"], lw=1.2, label="Vicon")
        for dev in ("WB-3", "InertiaCube3"):
            t, e = _aligned_euler(run, dev, m0)
            s = t <= 12
            ax.plot(t[s], e[s, col], color=colors[dev], lw=0.9, label=dev)
        ax.set_ylabel(f"{axis} [deg]")
        if k == 0:
            ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("Vicon time [s]")
    axes[0].set_title("Trial B, free rotations (aligned by the rig calibration)")
    figs["Trial B roll and pitch (the paper's Fig. 10)"] = _save(fig, out, "fig10_trial_b_roll_pitch", overwrite)
    plt.close(fig)

    # Fig. 11: roll in trial C, full and zoomed
    run = first["C"]
    ref_e = np.degrees(rot.to_euler_zyx(run.reference.q_wxyz))
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5))
    for ax, window in zip(axes, ((0, 40), (19.5, 21.5))):
        sel = (run.reference.t_s >= window[0]) & (run.reference.t_s <= window[1])
        ax.plot(run.reference.t_s[sel], ref_e[sel, 2], color=colors["Vicon"], lw=1.0, ls="--", label="Vicon", zorder=3)
        for dev in ("WB-3", "InertiaCube3"):
            t, e = _aligned_euler(run, dev, m0)
            s = (t >= window[0]) & (t <= window[1])
            zoomed = window[1] - window[0] < 5 and dev == "InertiaCube3"  # its samples, at their irregular times
            ax.plot(t[s], e[s, 2], color=colors[dev], lw=2.0 if dev == "WB-3" else 0.9, marker="." if zoomed else None, ms=4, label=dev)
        ax.set(xlabel="Vicon time [s]", ylabel="roll [deg]", xlim=window)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title("Trial C, roll rotations: full trial and 19.5-21.5 s")
    fig.tight_layout()
    figs["Trial C roll (the paper's Fig. 11)"] = _save(fig, out, "fig11_trial_c_roll", overwrite)
    plt.close(fig)

    # error over time, every trial
    fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharey=True)
    for ax, t in zip(axes, ("A", "B", "C", "D")):
        r = first[t]
        for dev in ("WB-3", "InertiaCube3"):
            scored = r.device(dev, m0).samples
            err = np.degrees(rot.angle_between(scored.q_ref_wxyz, scored.q_dev_wxyz))
            ax.plot(scored.t_s, err, color=colors[dev], lw=0.7, label=dev)
        ax.set(ylabel="error [deg]", title=f"trial {t}")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("Vicon time [s]")
    fig.suptitle("Attitude error over time (rotation angle, the rig's alignment)")
    fig.tight_layout()
    figs["Error over time"] = _save(fig, out, "fig_error_over_time", overwrite)
    plt.close(fig)

    # clocks: estimated minus true offset and drift; GA+DTW warp path against the true clock
    fig, axes = plt.subplots(1, 3 if "ga-dtw" in methods else 2, figsize=(12 if "ga-dtw" in methods else 9, 3.4))
    labels, off_err, drift_err, held = [], [], [], []
    for r in runs:
        for dev, m in ((dev, m) for dev in ("WB-3", "InertiaCube3") for m in ("rig", *methods)):
            al, tr = r.device(dev, m).alignment, r.device(dev, m).true_alignment
            labels.append(f"{r.trial}{r.seed} {'WB-3' if dev == 'WB-3' else 'IC3'} {m}")
            off_err.append((al.offset_s - tr.offset_s) * 1e3)
            drift_err.append(al.drift_ppm - tr.drift_ppm)
            held.append(not al.diagnostics.get("drift_identifiable", True))
    x, held = np.arange(len(labels)), np.array(held)
    axes[0].bar(x, off_err, color="tab:green")
    axes[0].set(ylabel="offset: estimated - true [ms]", title="clock offset at device time 0")
    drift_err = np.array(drift_err)
    axes[1].bar(x[~held], drift_err[~held], color="tab:purple", label="estimated")
    if held.any():  # not an estimate: the recording could not measure the drift, so it was held at 0
        axes[1].bar(x[held], drift_err[held], color="0.85", edgecolor="0.4", hatch="//", label="held at 0 (not identifiable)")
        axes[1].legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    axes[1].set_ylabel("drift: estimated - true [ppm]")
    axes[1].set_title("clock drift", pad=18 if held.any() else 6)
    for ax in axes[:2]:
        ax.set_xticks(x, labels, rotation=90, fontsize=6)
        ax.axhline(0, color="k", lw=0.5)
    if "ga-dtw" in methods:
        r = first["A"]
        res = r.device("WB-3", "ga-dtw").details  # the GA+DTW result, with its warp path
        tr = r.device("WB-3", "ga-dtw").true_alignment
        axes[2].plot(res.path_t_ref_s, (res.path_t_ref_s - tr.reference_time(res.path_t_dev_s)) * 1e3, lw=0.7, label="warp path")
        axes[2].axhline(0, color="k", lw=0.8, label="true clock")
        axes[2].set(xlabel="Vicon time [s]", ylabel="warped - true reference time [ms]", title="GA+DTW warp path, trial A, WB-3")
        axes[2].legend(fontsize=8)
    fig.tight_layout()
    figs["Clocks found against the truth"] = _save(fig, out, "fig_clocks", overwrite)
    plt.close(fig)
    return figs
