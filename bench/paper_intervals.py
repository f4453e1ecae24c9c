"""The paper report's intervals over many seeds: how often they hold the simulation's true error, and whether each holds
its own number (issue 39: ``imubench paper --seeds 12`` should cover 90-99 % of the rig's cells, no interval excluding
its point estimate).

Run: python bench/paper_intervals.py [--seeds 12] [--out bench/results]

Runs ``imubench paper --seeds N`` as a user would (a fresh output folder), then reads its ``results.json``: for every
rig cell (trial x device x total, roll, pitch, yaw where defined) whether its 95 % interval holds the true error and
whether it holds the printed number. Writes paper_intervals.md and .json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import write_result

REPO = Path(__file__).resolve().parents[1]


def cells(results: dict) -> list[dict]:
    """Every interval of the rig's rows: its trial, device, component, interval, printed number and true error."""
    out = []
    for trial, devices in results["tables"]["rig"].items():
        for device, c in devices.items():
            if not isinstance(c, dict):
                continue
            parts = [("total", c.get("total_ci95_deg"), c.get("total_rmse_deg"), c.get("true_total_rmse_deg"))]
            parts += [(ax, iv, (c.get("rms_deg") or {}).get(ax), (c.get("true_rms_deg") or {}).get(ax))
                      for ax, iv in (c.get("ci95_deg") or {}).items()]
            out += [{"trial": trial, "device": device, "component": name, "interval": iv, "value": v, "true": t}
                    for name, iv, v, t in parts if iv is not None and v is not None and t is not None]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=12)
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="paper-intervals-") as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "imubench", "-q", "paper", "--seeds", str(args.seeds), "--out", f"{tmp}/paper"], check=True)
        seconds = time.perf_counter() - start
        results = json.loads(Path(tmp, "paper", "results.json").read_text())
    found = cells(results)
    holds_truth = [c for c in found if c["interval"][0] <= c["true"] <= c["interval"][1]]
    holds_own = [c for c in found if c["interval"][0] <= c["value"] <= c["interval"][1]]
    doc = {"seeds": args.seeds, "seconds": seconds, "cells": found, "holds_truth": len(holds_truth), "holds_own": len(holds_own)}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "paper_intervals.json").write_text(json.dumps(doc, indent=1) + "\n")
    missed = [f"{c['trial']} {c['device']} {c['component']}" for c in found if c not in holds_truth]
    outside = [f"{c['trial']} {c['device']} {c['component']}" for c in found if c not in holds_own]
    text = "\n".join([
        f"# The paper report's intervals over {args.seeds} seeds",
        "",
        f"`python bench/paper_intervals.py --seeds {args.seeds}`: `imubench paper --seeds {args.seeds}` ({seconds:.0f} s), then its "
        "results.json. The rig's 95 % intervals (a moving-block bootstrap of the seeds' pooled samples, each draw under one of "
        "the alignments drawn from its stated uncertainty, reflected about the debiased number):",
        "",
        "| intervals | hold the true error | hold their own number |",
        "| --- | --- | --- |",
        f"| {len(found)} | {len(holds_truth)} ({100 * len(holds_truth) / len(found):.0f} %) | {len(holds_own)} |",
        "",
        f"Missed the true error: {', '.join(missed) or 'none'}. Excluded their own number: {', '.join(outside) or 'none'}.",
    ])
    write_result(args.out / "paper_intervals.md", text)
    print(text)


if __name__ == "__main__":
    main()
