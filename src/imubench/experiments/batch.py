"""``imubench batch CONFIG.toml``: a grid of (trial or recording x estimator x parameters x method) jobs on Dask.

A job is either a simulated trial and seed, whose WB-3 raw data go through the evaluation path
(:func:`imubench.pipeline.evaluation.evaluate`: the job's estimator and parameters, its alignment method,
the score against the Vicon attitude), or a recording folder (a ``manifest.json``: a real
session or an ``imubench simulate`` folder), whose every device is scored the same way, as
:func:`imubench.pipeline.evaluate` scores a recording with an estimator and a method. Jobs run on a Dask cluster: a
local one by default, or an existing scheduler. A finished job leaves ``jobs/<id>.json`` in the
output folder, so a rerun skips it; a failing job leaves ``jobs/<id>.error.json`` with its error
and is tried again on the next run; the others finish either way. ``results.csv`` and
``results.parquet`` collect every job, one row per scored device; ``summary.md`` and
``figures/<group>.png`` summarise them per recording (or simulated trial): a table of every
estimator, method and device, and one comparison figure (:mod:`imubench.report.batch`).

The configuration file::

    trials = ["A", "C"]               # simulated trials (built-in names or trial files) ...
    seeds = [0, 1]                    # ... and their seeds, or a count: seeds = 2
    recordings = ["session1", "sim/B",  # and/or recording folders, dataset files, patterns, or any streams, relative to
                  "broad/02_undisturbed_slow_rotation_B.hdf5", "repoimu/TStick/*.csv",  # this file
                  {reference = "run.bag#/vicon/rig/rig", devices = {imu = "run.bag#/imu/data_raw"}}]
    estimators = ["wb3", "vqf9d"]     # for the raw-IMU devices
    methods = ["truth", "fast"]       # any alignment method of imubench.sync.methods.METHODS (fast, physics, ...)
    mask = "movement"                 # optional: score the recordings' reference samples of this mask only (BROAD's movement)

    [params]                          # per estimator, a list of parameter sets (default: [{}])
    wb3 = [{acc_var_floor_g2 = 1e-4}, {acc_var_floor_g2 = 1e-2}]
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import time
import tomllib
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.io.files import resolved
from imubench.pipeline import METHODS, group_of

COLUMNS = ("job", "trial", "seed", "estimator", "params", "method", "rms_roll_deg", "rms_pitch_deg", "rms_yaw_deg",
           "total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg", "true_total_rmse_deg", "runtime_s", "error",
           "recording", "device")
KEYS = ("trials", "seeds", "recordings", "estimators", "methods", "params", "mask")
#: A grid with more jobs than this needs ``force``: a typo (seeds = 3000000) must not start a week of work.
MAX_JOBS = 10_000
#: Dask settings of the cluster a batch starts (and that an external scheduler should have): a job that kills
#: two workers is failed, and a worker holds only the job it runs.
CLUSTER_CONFIG = {"distributed.scheduler.allowed-failures": 1, "distributed.scheduler.worker-saturation": 1.0}
#: The folder a batch output keeps its job files in; a folder with it is a batch output.
JOBS = "jobs"


@dataclass(frozen=True)
class Job:
    """One grid point: a simulated ``trial`` and ``seed``, or a ``recording`` folder (then ``trial`` is
    empty and ``seed`` is -1); ``rig``: the rig file (``imubench calibrate``) of method ``rig``; ``mask``: the reference
    samples scored (a mask's name, such as BROAD's ``movement``; empty: all)."""

    trial: str
    seed: int
    estimator: str
    params: tuple[tuple[str, Any], ...]
    method: str
    recording: str = ""
    rig: str = ""
    mask: str = ""

    @property
    def id(self) -> str:
        key = [self.trial, self.seed, self.estimator, list(self.params), self.method] + ([self.recording] if self.recording else []) \
            + ([self.rig] if self.rig else []) + ([f"mask:{self.mask}"] if self.mask else [])
        return hashlib.sha256(json.dumps(key).encode()).hexdigest()[:16]

    def describe(self) -> dict[str, Any]:
        return {"job": self.id, "trial": self.trial or None, "seed": self.seed if not self.recording else None,
                "estimator": self.estimator, "params": json.dumps(dict(self.params), sort_keys=True), "method": self.method,
                "recording": self.recording or None}


def plain_value(value: Any) -> bool:
    """A parameter value that JSON keeps exactly: a number, a string, a bool, or a list of them."""
    if isinstance(value, list):
        return all(plain_value(v) for v in value)
    return isinstance(value, (bool, int, str)) or (isinstance(value, float) and value == value and abs(value) != float("inf"))


def dataset_recordings(folder: str | Path) -> list[str]:
    """A dataset's recordings in ``folder``, sorted by name: its recording folders (with a ``manifest.json``) and its
    dataset files (a format that pairs a reference with a raw IMU in one file, :attr:`imubench.io.format.Format.pairs`:
    BROAD's HDF5 trials, RepoIMU's CSV trials); an error where there is none."""
    from imubench import io

    p = Path(folder)
    if not p.is_dir():
        raise ImubenchError("expected a dataset's folder (of recording folders or dataset files)", source=p)
    found = []
    for entry in sorted(p.iterdir()):
        if entry.is_dir() and (entry / "manifest.json").is_file():
            found.append(str(resolved(entry)))
        elif entry.is_file():
            try:
                fmt = io.detect(entry)
            except ImubenchError:
                continue
            if fmt.pairs is not None:
                found.append(str(resolved(entry)))
    if not found:
        raise ImubenchError("no recording here: expected recording folders (with manifest.json) or dataset files that pair a "
                            "reference with an IMU (BROAD .hdf5, RepoIMU .csv)", source=p)
    return found


def recording_keys(value: Any, config: Path) -> list[str]:
    """The ``recordings`` entries as job keys: a recording folder, a dataset file (BROAD's, its ``optical`` against
    its ``imu``; RepoIMU's), a shell pattern of them (``"broad/*.hdf5"``: every match, sorted), or a table
    ``{reference = "FILE#STREAM", devices = {NAME = "FILE#STREAM"}}`` (a bag, a EuRoC folder, any files), paths relative
    to the configuration file; a table is kept as JSON."""
    import glob

    if value is None:
        return []
    if not (isinstance(value, list) and value):
        raise ImubenchError(f"recordings: expected a non-empty list of folders, BROAD files or tables, got {value!r}", source=config)
    out = []
    for k, entry in enumerate(value):
        where = f"recordings[{k}]"
        if isinstance(entry, str) and any(c in entry for c in "*?["):
            matches = sorted(glob.glob(str(config.parent / entry)))
            if not matches:
                raise ImubenchError(f"{where}: the pattern {entry!r} matches nothing", source=config)
            out += [str(resolved(Path(m))) for m in matches]
        elif isinstance(entry, str):
            path = resolved(config.parent / entry)
            if not (path.is_dir() or path.is_file()):
                raise ImubenchError(f"{where}: {entry!r} is neither a folder nor a file", source=config)
            out.append(str(path))
        elif isinstance(entry, dict) and set(entry) == {"reference", "devices"} and isinstance(entry["reference"], str) \
                and isinstance(entry["devices"], dict) and entry["devices"] and all(isinstance(v, str) for v in entry["devices"].values()):
            def absolute(spec: str) -> str:
                from imubench.io import split_stream

                file, stream = split_stream(spec)
                full = str(resolved(config.parent / file))
                return f"{full}#{stream}" if stream else full
            out.append(json.dumps({"reference": absolute(entry["reference"]),
                                   "devices": {n: absolute(v) for n, v in sorted(entry["devices"].items())}}, sort_keys=True))
        else:
            raise ImubenchError(f"{where}: expected a folder, a BROAD file or a table {{reference = \"FILE#STREAM\", devices = "
                                f"{{NAME = \"FILE#STREAM\"}}}}, got {entry!r}", source=config)
    return out


def recording_session(recording: str) -> Any:
    """The session of a job's ``recording`` key (see :func:`recording_keys`)."""
    from imubench.pipeline import load_session

    if recording.startswith("{"):
        spec = json.loads(recording)
        return load_session(reference=spec["reference"], devices=list(spec["devices"].items()), raw=True)
    if Path(recording).is_dir():
        return load_session(recording, raw=True)
    from imubench import io

    pairs = io.detect(recording).pairs
    if pairs is None:
        raise ImubenchError("a file recording is a dataset file that pairs a reference with an IMU (BROAD, RepoIMU); for other "
                            "files give a table {reference = \"FILE#STREAM\", devices = {NAME = \"FILE#STREAM\"}}", source=recording)
    reference, imu = pairs
    return load_session(reference=f"{recording}#{reference}", devices=[(imu, f"{recording}#{imu}")], raw=True)


def load_config(path: str | Path, *, force: bool = False) -> list[Job]:
    """The jobs of a batch configuration file (errors name the file and the key); a grid of more than
    :data:`MAX_JOBS` jobs needs ``force``."""
    from imubench.io.files import read_bytes

    p = Path(path)
    try:
        doc = tomllib.loads(read_bytes(p).decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ImubenchError(f"cannot read the batch configuration: {err}", source=p) from None
    except tomllib.TOMLDecodeError as err:
        raise ImubenchError(f"not valid TOML: {err}", source=p) from None
    except RecursionError:
        raise ImubenchError("not valid TOML: nested too deeply", source=p) from None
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

    recordings = recording_keys(doc.get("recordings"), p)
    trials = strings("trials", required=not recordings)
    estimators, methods = strings("estimators"), strings("methods")
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise ImubenchError(f"methods: {bad} are not among {list(METHODS)}", source=p)
    seeds = doc.get("seeds", 1)
    count = seeds if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds > 0 else None
    if not (count or (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds))):
        raise ImubenchError(f"seeds: expected a positive count or a list of non-negative integers, got {seeds!r}", source=p)
    params = doc.get("params", {})
    if not isinstance(params, dict) or not all(isinstance(v, list) and all(isinstance(d, dict) for d in v) for v in params.values()):
        raise ImubenchError("params: expected, per estimator, a list of parameter tables", source=p)
    unused = sorted(set(params) - set(estimators))
    if unused:
        raise ImubenchError(f"params: {unused} name no estimator the grid runs (estimators: {estimators}): a misspelt name, or add "
                            "it to estimators", source=p)
    for name, tables in params.items():
        for table in tables:
            for key, value in table.items():
                if not plain_value(value):
                    raise ImubenchError(f"params.{name}.{key}: expected a number, a string, a boolean or a list of them, "
                                        f"got {type(value).__name__} {value!r}", source=p)
    mask = doc.get("mask", "")
    if not isinstance(mask, str):
        raise ImubenchError(f"mask: expected the name of a mask of the recordings (such as BROAD's \"movement\"), got {mask!r}", source=p)
    if mask and not recordings:  # as tune's: a simulated trial holds no such mask, so it is the recordings' only
        raise ImubenchError("mask: it selects the recordings' samples, and there are no recordings", source=p)
    n_seeds = count or len(seeds)
    n_jobs = (len(trials) * n_seeds + len(recordings)) * len(methods) * sum(len(params.get(e) or [{}]) for e in estimators)
    if n_jobs > MAX_JOBS and not force:
        raise ImubenchError(f"the grid has {n_jobs} jobs, more than {MAX_JOBS}: force them to run them all", source=p, option="force")
    if count:
        seeds = list(range(count))
    sources = [(t, s, "") for t, s in itertools.product(trials, seeds)] + [("", -1, r) for r in recordings]
    return [
        Job(t, s, e, tuple(sorted(ps.items())), m, r, mask=mask if r else "")
        for (t, s, r), e, m in itertools.product(sources, estimators, methods)
        for ps in (params.get(e) or [{}])
    ]


def dataset_jobs(folder: str | Path, estimators: list[str], methods: list[str], *, mask: str = "") -> list[Job]:
    """The jobs that score every recording of a dataset's ``folder`` (:func:`dataset_recordings`) with each estimator
    and method, over ``mask`` (a mask's name; empty: every sample): a batch without a configuration file."""
    if not estimators or not methods:
        raise ImubenchError("a dataset's batch needs at least one estimator and one method", option="estimator" if not estimators else "method")
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise ImubenchError(f"methods {bad} are not among {list(METHODS)}", option="method")
    return [Job("", -1, e, (), m, r, mask=mask) for r, e, m in itertools.product(dataset_recordings(folder), estimators, methods)]


def run_job(job: Job) -> list[dict[str, Any]]:
    """Run one job: a row per scored device; an error becomes the one row's ``error`` (the job is isolated)."""
    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    try:
        from imubench.pipeline import AlignOptions, Session, evaluate

        if job.recording:
            session = recording_session(job.recording)
        else:
            from imubench.sim import load_trial, simulate

            session = Session.from_simulation(simulate(load_trial(job.trial), job.seed), ("wb3",))
        options = AlignOptions()
        if job.rig:
            from imubench.pipeline import load_rig

            options = AlignOptions(rig=load_rig(job.rig))
        result = evaluate(session, method=job.method, estimator=job.estimator, params=dict(job.params), options=options,
                          mask=job.mask or None)
        for name, dev in result.devices.items():
            e = dev.errors
            own = {} if dev.estimator else {"estimator": "-"}  # a device with its own attitude: no estimator ran on it
            if dev.status != "ok":
                rows.append(dict.fromkeys(COLUMNS) | job.describe() | own | {
                    "device": name, "error": f"alignment failed: {'; '.join(dev.alignment.failure)}"})
                continue
            rows.append(dict.fromkeys(COLUMNS) | job.describe() | own | {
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
    from imubench.io import read_json

    doc = read_json(path, "batch job file")
    if isinstance(doc, dict):
        doc = [doc]  # a job file written before rows per device holds one row
    if not (isinstance(doc, list) and doc and all(isinstance(r, dict) for r in doc)):
        raise ImubenchError("expected the rows of one job (a JSON list of objects)", source=path)
    return doc


def _check_out(out: Path, force: bool) -> None:
    """A batch writes into an empty or new folder, or resumes one of its own (a folder with ``jobs/``)."""
    from imubench.io.results import check_new_folder

    if out.is_dir() and any(out.iterdir()) and not (out / JOBS).is_dir():
        raise ImubenchError(f"the folder holds files and no {JOBS}/ folder: it is not a batch output, and nothing in it is "
                            "replaced, even when forced; choose another folder", source=out, option="out")
    if not (out / JOBS).is_dir():
        check_new_folder(out)


def _failed_row(job: Job, message: str) -> list[dict[str, Any]]:
    return [dict.fromkeys(COLUMNS) | job.describe() | {"error": message}]


def _write_job(jobs_dir: Path, rows: list[dict[str, Any]]) -> bool:
    """Write one job's rows (``<id>.json``, or ``<id>.error.json`` if any row failed); True if it succeeded."""
    from imubench.io.results import write_text

    job_id = rows[0]["job"]
    ok = all(row["error"] is None for row in rows)
    write_text(json.dumps(rows, indent=1), jobs_dir / (f"{job_id}.json" if ok else f"{job_id}.error.json"), overwrite=True)
    if ok and (jobs_dir / f"{job_id}.error.json").exists():
        (jobs_dir / f"{job_id}.error.json").unlink()
    return ok


def read_table(jobs: list[Job], out: Path) -> Any:
    """The rows of every job of ``jobs`` that has a job file in ``out``, as a table (:data:`COLUMNS`)."""
    import pandas as pd

    jobs_dir = out / JOBS
    rows = []
    for j in jobs:
        for name in (f"{j.id}.json", f"{j.id}.error.json"):
            if (jobs_dir / name).exists():
                rows += _read_rows(jobs_dir / name)
                break
    return pd.DataFrame(rows, columns=list(COLUMNS))


def write_outputs(jobs: list[Job], out: Path) -> Any:
    """``results.csv`` and ``results.parquet`` of every job that has a job file (each written whole or not at all) and
    ``summary.md`` with its figures; returns the table."""
    from imubench.io.results import new_file
    from imubench.report.batch import write_summary

    table = read_table(jobs, out)
    with new_file(out / "results.csv", overwrite=True) as tmp:
        table.to_csv(tmp, index=False)
    with new_file(out / "results.parquet", overwrite=True) as tmp:
        table.to_parquet(tmp, index=False)
    write_summary(table, out, group_of)
    return table


def run_batch(config: str | Path, out: str | Path, *, force: bool = False, **options: Any) -> dict[str, Any]:
    """Run the grid of ``config`` on Dask; write ``out/jobs/*.json``, ``results.csv`` and ``results.parquet``
    (:func:`run_jobs`, whose ``scheduler``, ``workers`` and ``progress`` it takes).

    ``out`` is a new or empty folder, or an earlier run's (its finished jobs are skipped; with ``force``
    every job is run again, and a grid over :data:`MAX_JOBS` jobs is accepted). A job that raises, or that
    kills its Dask worker, is a failed row; the others finish. Interrupted (Ctrl-C, SIGTERM), the tables of
    the jobs finished so far are written before the interrupt goes on (``result["interrupted"]`` in the
    :class:`BatchInterrupted` raised).
    """
    return run_jobs(load_config(config, force=force), out, force=force, **options)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int = 2) -> Iterator[Any]:
    """A Dask client on ``scheduler``, or on a local cluster of ``workers`` processes (one thread each, so that a
    dying worker takes no queued job with it; a job that kills its worker is failed when it kills a second one)."""
    import dask
    from dask.distributed import Client, LocalCluster

    cluster = None
    with dask.config.set(CLUSTER_CONFIG):
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        try:
            with Client(scheduler or cluster) as client:
                yield client
        finally:
            if cluster is not None:
                cluster.close()


def run_jobs(
    jobs: list[Job],
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int = 2,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
    client: Any = None,
    write: bool = True,
) -> dict[str, Any]:
    """Run ``jobs`` on Dask into ``out`` as :func:`run_batch` does (``imubench tune`` makes its own jobs; it passes the
    ``client`` of :func:`dask_client` that it keeps open between rounds, else one is opened for the jobs to run).
    Without ``write`` the tables and the summary are not written (:func:`write_outputs`: a search writes them once,
    of all its rounds); the result's table is the jobs' all the same."""
    from dask.distributed import as_completed

    out = Path(out)
    _check_out(out, force)
    jobs_dir = out / JOBS
    jobs_dir.mkdir(parents=True, exist_ok=True)
    todo = [j for j in jobs if force or not (jobs_dir / f"{j.id}.json").exists()]
    skipped = len(jobs) - len(todo)
    failed = done = 0
    interrupted = False
    if todo:
        with contextlib.nullcontext(client) if client is not None else dask_client(scheduler, workers) as c:
            futures = {c.submit(run_job, j, pure=False, key=f"job-{j.id}"): j for j in todo}
            try:
                for future in as_completed(futures):
                    try:
                        rows = future.result()
                    except Exception as err:  # noqa: BLE001 - a job that killed its worker, or that the cluster lost
                        rows = _failed_row(futures[future], f"the job's worker died ({type(err).__name__}: {err}): the job "
                                           "crashed its process (out of memory, a signal, a crash in compiled code)")
                    failed += not _write_job(jobs_dir, rows)
                    done += 1
                    if progress:
                        progress(done, len(todo))
            except KeyboardInterrupt:
                interrupted = True
                c.cancel(list(futures))
    table = write_outputs(jobs, out) if write else read_table(jobs, out)
    result = {"jobs": len(jobs), "run": done, "skipped": skipped, "failed": failed, "table": table}
    if interrupted:
        raise BatchInterrupted(result)
    return result


class BatchInterrupted(KeyboardInterrupt):
    """An interrupted batch: the tables of the jobs that finished were written; ``result`` is what
    :func:`run_batch` would have returned for them."""

    def __init__(self, result: dict[str, Any]) -> None:
        super().__init__("interrupted")
        self.result = result
