"""``imubench batch CONFIG.toml``: a grid of (trial or recording x estimator x parameters x method) jobs on Dask.

A job is either a simulated trial and seed, whose WB-3 raw data go through the evaluation path
(:func:`imubench.evaluate.evaluate`: the job's estimator and parameters, its alignment method,
the score against the Vicon attitude), or a recording folder (a ``manifest.json``: a real
session or an ``imubench simulate`` folder), whose every device is scored the same way, as
``imubench score DIR --filter ESTIMATOR --method METHOD`` would. Jobs run on a Dask cluster: a
local one by default, or an existing scheduler. A finished job leaves ``jobs/<id>.json`` in the
output folder, so a rerun skips it; a failing job leaves ``jobs/<id>.error.json`` with its error
and is tried again on the next run; the others finish either way. ``results.csv`` and
``results.parquet`` collect every job, one row per scored device.

The configuration file::

    trials = ["A", "C"]               # simulated trials (built-in names or trial files) ...
    seeds = [0, 1]                    # ... and their seeds, or a count: seeds = 2
    recordings = ["session1", "sim/B"]  # and/or recording folders, relative to this file
    estimators = ["wb3", "vqf9d"]     # for the raw-IMU devices
    methods = ["truth", "fast"]       # any alignment method: none | truth | fast | ga-dtw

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
from imubench.evaluate import METHODS

COLUMNS = ("job", "trial", "seed", "estimator", "params", "method", "rms_roll_deg", "rms_pitch_deg", "rms_yaw_deg",
           "total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg", "true_total_rmse_deg", "runtime_s", "error",
           "recording", "device")
KEYS = ("trials", "seeds", "recordings", "estimators", "methods", "params")


@dataclass(frozen=True)
class Job:
    """One grid point: a simulated ``trial`` and ``seed``, or a ``recording`` folder (then ``trial`` is
    empty and ``seed`` is -1)."""

    trial: str
    seed: int
    estimator: str
    params: tuple[tuple[str, Any], ...]
    method: str
    recording: str = ""

    @property
    def id(self) -> str:
        key = [self.trial, self.seed, self.estimator, list(self.params), self.method] + ([self.recording] if self.recording else [])
        return hashlib.sha256(json.dumps(key).encode()).hexdigest()[:16]

    def describe(self) -> dict[str, Any]:
        return {"job": self.id, "trial": self.trial or None, "seed": self.seed if not self.recording else None,
                "estimator": self.estimator, "params": json.dumps(dict(self.params), sort_keys=True), "method": self.method,
                "recording": self.recording or None}


def load_config(path: str | Path) -> list[Job]:
    """The jobs of a batch configuration file (errors name the file and the key)."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ImubenchError(f"cannot read the batch configuration: {err}", source=p) from None
    except tomllib.TOMLDecodeError as err:
        raise ImubenchError(f"not valid TOML: {err}", source=p) from None
    unknown = set(doc) - set(KEYS)
    if unknown:
        raise ImubenchError(f"unknown keys {sorted(unknown)} (known: {', '.join(KEYS)})", source=p)

    def strings(key: str, required: bool = True) -> list[str]:
        v = doc.get(key)
        if v is None and not required:
            return []
        if not (isinstance(v, list) and v and all(isinstance(x, str) for x in v)):
            raise ImubenchError(f"{key}: expected a non-empty list of names, got {v!r}", source=p)
        return v

    recordings = [str((p.parent / r).resolve()) for r in strings("recordings", required=False)]
    trials = strings("trials", required=not recordings)
    estimators, methods = strings("estimators"), strings("methods")
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise ImubenchError(f"methods: {bad} are not among {list(METHODS)}", source=p)
    missing = [r for r in recordings if not Path(r).is_dir()]
    if missing:
        raise ImubenchError(f"recordings: {missing} are not folders", source=p)
    seeds = doc.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds > 0:
        seeds = list(range(seeds))
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and s >= 0 for s in seeds)):
        raise ImubenchError(f"seeds: expected a positive count or a list of non-negative integers, got {seeds!r}", source=p)
    params = doc.get("params", {})
    if not isinstance(params, dict) or not all(isinstance(v, list) and all(isinstance(d, dict) for d in v) for v in params.values()):
        raise ImubenchError("params: expected, per estimator, a list of parameter tables", source=p)
    sources = [(t, s, "") for t, s in itertools.product(trials, seeds)] + [("", -1, r) for r in recordings]
    return [
        Job(t, s, e, tuple(sorted(ps.items())), m, r)
        for (t, s, r), e, m in itertools.product(sources, estimators, methods)
        for ps in (params.get(e) or [{}])
    ]


def run_job(job: Job) -> list[dict[str, Any]]:
    """Run one job: a row per scored device; an error becomes the one row's ``error`` (the job is isolated)."""
    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    try:
        from imubench.evaluate import Session, evaluate

        if job.recording:
            from imubench.loading import load_session

            session = load_session(job.recording, raw=True)
        else:
            from imubench.sim import load_trial, simulate

            session = Session.from_simulation(simulate(load_trial(job.trial), job.seed), ("wb3",))
        result = evaluate(session, method=job.method, estimator=job.estimator, params=dict(job.params))
        for name, dev in result.devices.items():
            e = dev.errors
            rows.append(dict.fromkeys(COLUMNS) | job.describe() | {
                "device": name, "rms_roll_deg": e.rms_roll_deg, "rms_pitch_deg": e.rms_pitch_deg, "rms_yaw_deg": e.rms_yaw_deg,
                "total_rmse_deg": e.total_rmse_deg, "heading_rmse_deg": e.heading_rmse_deg, "inclination_rmse_deg": e.inclination_rmse_deg,
                "true_total_rmse_deg": dev.true_errors.total_rmse_deg if dev.true_errors else None})
    except Exception as err:  # noqa: BLE001 - a failing job is recorded, never allowed to stop the others
        message = f"{type(err).__name__}: {err}" if isinstance(err, ImubenchError) else "".join(traceback.format_exception_only(err)).strip()
        rows = [dict.fromkeys(COLUMNS) | job.describe() | {"error": message}]
    for row in rows:
        row["runtime_s"] = time.perf_counter() - start
    return rows


def _read_rows(path: Path) -> list[dict[str, Any]]:
    doc = json.loads(path.read_text())
    return doc if isinstance(doc, list) else [doc]  # a job file written before rows per device holds one row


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
                    rows = future.result()
                    job_id = rows[0]["job"]
                    ok = all(row["error"] is None for row in rows)
                    failed += not ok
                    target = jobs_dir / (f"{job_id}.json" if ok else f"{job_id}.error.json")
                    tmp = target.with_suffix(".part")
                    tmp.write_text(json.dumps(rows, indent=1))
                    tmp.replace(target)
                    if ok and (jobs_dir / f"{job_id}.error.json").exists():
                        (jobs_dir / f"{job_id}.error.json").unlink()
                    if progress:
                        progress(done, len(todo))
        finally:
            if cluster is not None:
                cluster.close()
    rows = []
    for j in jobs:
        for name in (f"{j.id}.json", f"{j.id}.error.json"):
            if (jobs_dir / name).exists():
                rows += _read_rows(jobs_dir / name)
                break
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    table.to_csv(out / "results.csv", index=False)
    table.to_parquet(out / "results.parquet", index=False)
    return {"jobs": len(jobs), "run": len(todo), "skipped": skipped, "failed": failed, "table": table}
