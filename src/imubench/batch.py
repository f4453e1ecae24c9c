"""``imubench batch CONFIG.toml``: a grid of (trial x seed x estimator x parameters x method) jobs on Dask.

Each job simulates its trial and seed, runs the estimator on the WB-3's raw data, aligns it
(``truth``, ``fast`` or ``ga-dtw``) and scores it against the Vicon attitude. Jobs run on a
Dask cluster: a local one by default, or an existing scheduler. A finished job leaves
``jobs/<id>.json`` in the output folder, so a rerun skips it; a failing job leaves
``jobs/<id>.error.json`` with its error and is tried again on the next run; the others
finish either way. ``results.csv`` and ``results.parquet`` collect every job.

The configuration file::

    trials = ["A", "C"]
    seeds = [0, 1]                    # or a count: seeds = 2
    estimators = ["wb3", "vqf9d"]
    methods = ["truth", "fast"]       # truth | fast | ga-dtw

    [params]                          # per estimator, a list of parameter sets (default: [{}])
    wb3 = [{acc_var_floor_g2 = 1e-4}, {acc_var_floor_g2 = 1e-2}]
"""

from __future__ import annotations

import hashlib
import itertools
import json
import time
import tomllib
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from imubench.core.errors import ImubenchError

METHODS = ("truth", "fast", "ga-dtw")
COLUMNS = ("job", "trial", "seed", "estimator", "params", "method", "rms_roll_deg", "rms_pitch_deg", "rms_yaw_deg",
           "total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg", "true_total_rmse_deg", "runtime_s", "error")


@dataclass(frozen=True)
class Job:
    """One grid point."""

    trial: str
    seed: int
    estimator: str
    params: tuple[tuple[str, Any], ...]
    method: str

    @property
    def id(self) -> str:
        text = json.dumps([self.trial, self.seed, self.estimator, list(self.params), self.method])
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def describe(self) -> dict[str, Any]:
        return {"job": self.id, "trial": self.trial, "seed": self.seed, "estimator": self.estimator,
                "params": json.dumps(dict(self.params), sort_keys=True), "method": self.method}


def load_config(path: str | Path) -> list[Job]:
    """The jobs of a batch configuration file (errors name the file and the key)."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ImubenchError(f"cannot read the batch configuration: {err}", source=p) from None
    except tomllib.TOMLDecodeError as err:
        raise ImubenchError(f"not valid TOML: {err}", source=p) from None
    unknown = set(doc) - {"trials", "seeds", "estimators", "methods", "params"}
    if unknown:
        raise ImubenchError(f"unknown keys {sorted(unknown)} (known: trials, seeds, estimators, methods, params)", source=p)

    def strings(key: str) -> list[str]:
        v = doc.get(key)
        if not (isinstance(v, list) and v and all(isinstance(x, str) for x in v)):
            raise ImubenchError(f"{key}: expected a non-empty list of names, got {v!r}", source=p)
        return v

    trials, estimators, methods = strings("trials"), strings("estimators"), strings("methods")
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise ImubenchError(f"methods: {bad} are not among {list(METHODS)}", source=p)
    seeds = doc.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds > 0:
        seeds = list(range(seeds))
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and s >= 0 for s in seeds)):
        raise ImubenchError(f"seeds: expected a positive count or a list of non-negative integers, got {seeds!r}", source=p)
    params = doc.get("params", {})
    if not isinstance(params, dict) or not all(isinstance(v, list) and all(isinstance(d, dict) for d in v) for v in params.values()):
        raise ImubenchError("params: expected, per estimator, a list of parameter tables", source=p)
    return [
        Job(t, s, e, tuple(sorted(ps.items())), m)
        for t, s, e, m in itertools.product(trials, seeds, estimators, methods)
        for ps in (params.get(e) or [{}])
    ]


def run_job(job: Job) -> dict[str, Any]:
    """Run one job; an error becomes the row's ``error`` (the job is isolated)."""
    start = time.perf_counter()
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    row.update(job.describe())
    try:
        from imubench.estimators import estimate
        from imubench.loading import markers_to_attitude
        from imubench.score import score
        from imubench.sim import load_trial, simulate
        from imubench.sync import alignment_from_truth

        sim = simulate(load_trial(job.trial), job.seed)
        ref = markers_to_attitude(sim.vicon)
        att = estimate(sim.wb3, job.estimator, **dict(job.params))
        truth = alignment_from_truth(sim.truth_document(), "wb3", att.parent)
        if job.method == "truth":
            alignment = truth
        elif job.method == "fast":
            from imubench.sync.fast import align_fast

            alignment = align_fast(ref, att)
        else:
            from imubench.sync.ga_dtw import align_ga_dtw

            alignment = align_ga_dtw(ref, att).alignment
        dev = score(ref, {"wb3": att}, align=job.method, alignments={"wb3": alignment}, true_alignments={"wb3": truth}).devices["wb3"]
        e = dev.errors
        row.update(rms_roll_deg=e.rms_roll_deg, rms_pitch_deg=e.rms_pitch_deg, rms_yaw_deg=e.rms_yaw_deg,
                   total_rmse_deg=e.total_rmse_deg, heading_rmse_deg=e.heading_rmse_deg, inclination_rmse_deg=e.inclination_rmse_deg,
                   true_total_rmse_deg=dev.true_errors.total_rmse_deg if dev.true_errors else None)
    except Exception as err:  # noqa: BLE001 - a failing job is recorded, never allowed to stop the others
        row["error"] = f"{type(err).__name__}: {err}" if isinstance(err, ImubenchError) else "".join(traceback.format_exception_only(err)).strip()
    row["runtime_s"] = time.perf_counter() - start
    return row


def run_batch(
    config: str | Path,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int = 2,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Run the grid of ``config`` on Dask; write ``out/jobs/*.json``, ``results.csv`` and ``results.parquet``."""
    import pandas as pd
    from dask.distributed import Client, LocalCluster, as_completed

    jobs = load_config(config)
    out = Path(out)
    jobs_dir = out / "jobs"
    jobs_dir.mkdir(parents=True, exist_ok=True)
    todo = [j for j in jobs if not (jobs_dir / f"{j.id}.json").exists()]
    skipped = len(jobs) - len(todo)
    failed = 0
    if todo:
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        try:
            with Client(scheduler or cluster) as client:
                futures = client.map(run_job, todo, pure=False)
                for done, future in enumerate(as_completed(futures), start=1):
                    row = future.result()
                    ok = row["error"] is None
                    failed += not ok
                    target = jobs_dir / (f"{row['job']}.json" if ok else f"{row['job']}.error.json")
                    tmp = target.with_suffix(".part")
                    tmp.write_text(json.dumps(row, indent=1))
                    tmp.replace(target)
                    if ok and (jobs_dir / f"{row['job']}.error.json").exists():
                        (jobs_dir / f"{row['job']}.error.json").unlink()
                    if progress:
                        progress(done, len(todo))
        finally:
            if cluster is not None:
                cluster.close()
    rows = []
    for j in jobs:
        for name in (f"{j.id}.json", f"{j.id}.error.json"):
            if (jobs_dir / name).exists():
                rows.append(json.loads((jobs_dir / name).read_text()))
                break
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    table.to_csv(out / "results.csv", index=False)
    table.to_parquet(out / "results.parquet", index=False)
    return {"jobs": len(jobs), "run": len(todo), "skipped": skipped, "failed": failed, "table": table}
