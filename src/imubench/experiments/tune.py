"""``imubench tune CONFIG.toml``: an estimator's parameters searched over a set of recordings, as BROAD's
evaluation does.

Every point of a parameter grid (and the estimator's defaults) is run on every recording as a batch job
(:func:`imubench.experiments.batch.run_jobs`: on Dask, resumable: a rerun skips the finished jobs). A simulated trial is
scored against its truth (the true clock and alignment: nothing fitted); a recording with ``method``
(``physics`` by default, ``rig`` with a rig file, or a fitted method, which is marked: a fit absorbs the
filter's mean error, so tuning against it rewards a constant heading error). Then, from the total RMS error
of each point on each recording:

* each recording's best point;
* the *trial-agnostic good parameters* (BROAD's TAGP): the point with the least mean error over all
  recordings, and its error on each (a recording that every point failed on, such as one whose physics fails,
  is left out and named);
* the region within ``margin_deg`` (0.5 deg) of that optimum: the points whose mean error is no more than
  that above it, and the range of each parameter among them;
* per parameter, the mean error against its value with the others held at the TAGP's (a figure).

The configuration file::

    estimator = "wb3"
    trials = ["A", "B", "C", "D"]    # simulated trials, scored against their truth ...
    seeds = 2
    recordings = ["../data/broad/02_undisturbed_slow_rotation_B.hdf5"]   # ... and recordings, by `method`
    method = "physics"               # for the recordings: physics (default), rig (with rig = "RIG.json"), none (the
                                     # files' own alignment, as BROAD evaluates), or fitted
    # mask = "movement"              # the recordings' samples scored: a mask they hold (default: all)
    # rig = "rig.json"               # with method = "rig": a rig file (imubench calibrate), relative to this file
    margin_deg = 0.5

    [grid]                           # each parameter's values; every combination is a point
    acc_var_floor_g2 = [1e-4, 1e-3, 1e-2]
    mag_var = [3e-3, 1e-2, 3e-2]

or, in place of ``[grid]``, a search by optuna's TPE sampler over ranges::

    [space]                          # each parameter's range: low, high (log = true for a log scale, int = true), or choices
    acc_var_floor_g2 = {low = 1e-4, high = 3e-2, log = true}
    mag_var = {low = 1e-3, high = 1e-1, log = true}
    [search]
    trials = 24                      # points searched (besides the defaults)
    seed = 0                         # the sampler's seed: the same seed, the same points
    batch = 4                        # points asked at a time (run in parallel; TPE's constant liar keeps them apart)

A search is resumable like the grid: its points are asked again in the same order from the same seed and the
same results, so a rerun finds their jobs done and goes on from the first unfinished one.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from imubench.core.errors import ImubenchError
from imubench.experiments.batch import MAX_JOBS, Job, plain_value, recording_keys
from imubench.io.files import resolved
from imubench.pipeline import METHODS, scoring_kind

KEYS = ("estimator", "trials", "seeds", "recordings", "method", "rig", "mask", "margin_deg", "grid", "space", "search")
#: A search's settings and their defaults (``[search]``).
SEARCH = {"trials": 24, "seed": 0, "batch": 4}
#: The label of the estimator's own defaults, which every tuning runs beside the grid.
DEFAULTS = "defaults"


@dataclass(frozen=True)
class TuneConfig:
    """A tuning's configuration (module docstring): the estimator, the grid's points (each a parameter table;
    the first is the defaults, ``{}``), the simulated trials and seeds, the recordings and their method, and
    the region's margin."""

    estimator: str
    parameters: tuple[str, ...]
    points: tuple[tuple[tuple[str, Any], ...], ...]
    trials: tuple[str, ...]
    seeds: tuple[int, ...]
    recordings: tuple[str, ...]
    method: str
    margin_deg: float
    source: str
    space: tuple[tuple[str, dict[str, Any]], ...] = ()
    search: tuple[tuple[str, int], ...] = ()
    rig: str = ""
    mask: str = ""

    def jobs(self) -> list[Job]:
        """The batch jobs: every point on every simulated trial and seed (method truth, every sample) and every
        recording (its method, over its ``mask``)."""
        sims = [(t, s, "", "truth", "", "") for t, s in itertools.product(self.trials, self.seeds)]
        recs = [("", -1, r, self.method, self.rig, self.mask) for r in self.recordings]
        return [Job(t, s, self.estimator, point, m, r, g, k) for (t, s, r, m, g, k) in sims + recs for point in self.points]


def load_tune_config(path: str | Path, *, force: bool = False) -> TuneConfig:
    """The tuning of a configuration file (errors name the file and the key)."""
    from imubench import estimators
    from imubench.io.files import read_bytes

    p = Path(path)
    try:
        doc = tomllib.loads(read_bytes(p).decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise ImubenchError(f"not a readable TOML tuning configuration: {err}", source=p) from None
    unknown = set(doc) - set(KEYS)
    if unknown:
        raise ImubenchError(f"unknown keys {sorted(unknown)} (known: {', '.join(KEYS)})", source=p)
    estimator = doc.get("estimator")
    if not isinstance(estimator, str) or estimator not in estimators.available():
        raise ImubenchError(f"estimator: expected one of {sorted(estimators.available())}, got {estimator!r}", source=p)
    grid = doc.get("grid")
    if ("grid" in doc) == ("space" in doc):
        raise ImubenchError("expected a [grid] of values or a [space] of ranges to search, one of the two", source=p)
    space = _space(doc["space"], p) if "space" in doc else ()
    search = _search_settings(doc.get("search", {}), p) if space else ()
    if "search" in doc and not space:
        raise ImubenchError("search: a [search] goes with a [space] of ranges, not a [grid]", source=p)
    if space:
        grid = {name: [] for name, _ in space}
    elif not (isinstance(grid, dict) and grid and all(isinstance(v, list) and v and all(plain_value(x) for x in v) for v in grid.values())):
        raise ImubenchError("grid: expected a table of parameter -> a non-empty list of values", source=p)
    recordings = tuple(recording_keys(doc.get("recordings"), p))
    trials = doc.get("trials", [])
    if not (isinstance(trials, list) and all(isinstance(t, str) for t in trials)) or not (trials or recordings):
        raise ImubenchError(f"trials: expected a list of trial names (or give recordings), got {trials!r}", source=p)
    seeds = doc.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds > 0:
        seeds = list(range(seeds))
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)):
        raise ImubenchError(f"seeds: expected a positive count or a list of non-negative integers, got {seeds!r}", source=p)
    method = doc.get("method", "physics")
    if method not in METHODS or method == "truth":
        raise ImubenchError(f"method: expected an alignment method for the recordings ({', '.join(m for m in METHODS if m != 'truth')}), "
                            f"got {method!r}", source=p)
    mask = doc.get("mask", "")
    if not isinstance(mask, str):
        raise ImubenchError(f"mask: expected the name of a mask the recordings hold (BROAD's \"movement\"), got {mask!r}", source=p)
    if mask and not recordings:
        raise ImubenchError("mask: it selects the recordings' samples, and there are no recordings", source=p)
    rig = doc.get("rig", "")
    if (method == "rig") != bool(rig) or not isinstance(rig, str):
        raise ImubenchError(f"rig: method \"rig\" takes a rig file (rig = \"RIG.json\", imubench calibrate), and only it; got "
                            f"method {method!r} and rig {rig!r}", source=p)
    if rig:
        rig_path = resolved(p.parent / rig)
        if not rig_path.is_file():
            raise ImubenchError(f"rig: {rig!r} is not a file", source=p)
        rig = str(rig_path)
    margin = doc.get("margin_deg", 0.5)
    if not (isinstance(margin, (int, float)) and not isinstance(margin, bool) and math.isfinite(margin) and margin >= 0):
        raise ImubenchError(f"margin_deg: expected a non-negative number of degrees, got {margin!r}", source=p)
    names = tuple(sorted(grid))
    grid_points = () if space else tuple(tuple(zip(names, values)) for values in itertools.product(*(grid[n] for n in names)))
    defaults = _defaults(estimator)
    # a point given twice, or one that is the estimator's defaults (which every tuning runs), runs once
    points = ((),) + tuple(dict.fromkeys(q for q in grid_points if not all(defaults.get(k, _NONE) == v for k, v in q)))
    config = TuneConfig(estimator, names, points, tuple(trials), tuple(seeds), recordings, method, float(margin), str(p), space, search, rig,
                        mask)
    n = len(config.jobs()) * (1 + dict(search)["trials"] if search else 1)
    if n > MAX_JOBS and not force:
        raise ImubenchError(f"the tuning has {n} jobs, more than {MAX_JOBS}: force them to run them all", source=p, option="force")
    return config


_NONE = object()


def _defaults(estimator: str) -> dict[str, Any]:
    """The estimator's parameters' default values (those its Params dataclass states)."""
    from imubench import estimators

    params = estimators.get(estimator).params
    return {} if params is None else {f.name: f.default for f in dataclasses.fields(params) if f.default is not dataclasses.MISSING}


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _space(doc: Any, p: Path) -> tuple[tuple[str, dict[str, Any]], ...]:
    """``[space]``: per parameter ``{low, high[, log][, int]}`` or ``{choices = [...]}`` (errors name the key)."""
    if not (isinstance(doc, dict) and doc):
        raise ImubenchError("space: expected a table of parameter -> {low = ..., high = ...} or {choices = [...]}", source=p)
    out = []
    for name in sorted(doc):
        r = doc[name]
        where = f"space.{name}"
        if isinstance(r, dict) and set(r) == {"choices"}:
            if not (isinstance(r["choices"], list) and r["choices"] and all(plain_value(x) for x in r["choices"])):
                raise ImubenchError(f"{where}.choices: expected a non-empty list of values", source=p)
        elif isinstance(r, dict) and {"low", "high"} <= set(r) <= {"low", "high", "log", "int"}:
            if not (_number(r["low"]) and _number(r["high"]) and r["low"] < r["high"]):
                raise ImubenchError(f"{where}: expected numbers low < high, got {r['low']!r} and {r['high']!r}", source=p)
            if not all(isinstance(r.get(k, False), bool) for k in ("log", "int")):
                raise ImubenchError(f"{where}: log and int are true or false", source=p)
            if r.get("log") and r["low"] <= 0:
                raise ImubenchError(f"{where}: a log range needs low > 0, got {r['low']!r}", source=p)
            if r.get("int") and not all(float(r[k]).is_integer() for k in ("low", "high")):
                raise ImubenchError(f"{where}: an int range needs whole low and high", source=p)
        else:
            raise ImubenchError(f"{where}: expected {{low = ..., high = ...[, log = true][, int = true]}} or {{choices = [...]}}, got {r!r}",
                                source=p)
        out.append((name, dict(r)))
    return tuple(out)


def _search_settings(doc: Any, p: Path) -> tuple[tuple[str, int], ...]:
    if not isinstance(doc, dict) or set(doc) - set(SEARCH):
        raise ImubenchError(f"search: expected a table of {', '.join(SEARCH)}, got {doc!r}", source=p)
    out = {**SEARCH, **doc}
    for key, value in out.items():
        if not (isinstance(value, int) and not isinstance(value, bool) and (value >= 0 if key == "seed" else value > 0)):
            raise ImubenchError(f"search.{key}: expected a {'non-negative' if key == 'seed' else 'positive'} integer, got {value!r}", source=p)
    return tuple(out.items())


def _distributions(config: TuneConfig) -> dict[str, Any]:
    from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

    out = {}
    for name, r in config.space:
        if "choices" in r:
            out[name] = CategoricalDistribution(r["choices"])
        elif r.get("int"):
            out[name] = IntDistribution(int(r["low"]), int(r["high"]), log=bool(r.get("log")))
        else:
            out[name] = FloatDistribution(float(r["low"]), float(r["high"]), log=bool(r.get("log")))
    return out


def _errors(table: Any) -> tuple[dict[str, dict[str, float]], list[dict[str, str]], list[str]]:
    """Per point (its params key) each recording's total RMS error, the failures, and the recordings, from a batch table."""
    errors: dict[str, dict[str, float]] = {}
    failures, recordings = [], []
    for row in table.to_dict("records"):
        if row.get("estimator") == "-":  # a device with its own attitude: the estimator did not run on it
            continue
        rec = _recording_of(row) + ("" if row.get("device") in (None, "imu", "wb3") or not isinstance(row.get("device"), str)
                                    else f" ({row['device']})")
        if rec not in recordings:
            recordings.append(rec)
        err = row.get("error")
        if isinstance(err, str) and err:
            failures.append({"params": row["params"], "recording": rec, "error": err})
            continue
        errors.setdefault(row["params"], {})[rec] = float(row["total_rmse_deg"])
    return errors, failures, recordings


def search(config: TuneConfig, out: str | Path, *, scheduler: str | None = None, workers: int = 2, force: bool = False,
           progress: Any = None) -> tuple[TuneConfig, dict[str, Any]]:
    """Search ``config.space`` with optuna's TPE sampler (seeded; ``batch`` points asked at a time with the constant
    liar, run together on one Dask client): each point's objective is its mean error over the recordings any point
    has scored so far (a point that failed on one of them is a failed trial). Returns the configuration with the
    points searched (the defaults first) and the batch's counts with the table of every job."""
    import optuna

    from imubench.experiments.batch import dask_client, run_jobs, write_outputs

    settings = dict(config.search)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=settings["seed"], constant_liar=True,
                                         n_startup_trials=min(10, max(1, settings["trials"] // 3)))
    study = optuna.create_study(direction="minimize", sampler=sampler)
    dists = _distributions(config)
    points: list[tuple[tuple[str, Any], ...]] = [()]
    counts = {"jobs": 0, "run": 0, "skipped": 0, "failed": 0}
    scored: list[str] = []
    new: list[tuple[tuple[str, Any], ...]] = []
    try:
        with dask_client(scheduler, workers) as client:
            while len(points) - 1 < settings["trials"]:
                asked = [study.ask(dists) for _ in range(min(settings["batch"], settings["trials"] - len(points) + 1))]
                new = [tuple((name, t.params[name]) for name in config.parameters) for t in asked]
                fresh = dataclasses.replace(config, points=tuple(([()] if len(points) == 1 else []) + new))
                ran = run_jobs(fresh.jobs(), out, force=force, progress=progress, client=client, write=False)  # the tables once, below
                for k in ("jobs", "run", "skipped", "failed"):
                    counts[k] += ran[k]
                errors, _, recordings = _errors(ran["table"])
                scored += [r for r in recordings if r not in scored and any(r in per for per in errors.values())]
                for trial, point in zip(asked, new):
                    per = errors.get(json.dumps(dict(point), sort_keys=True), {})
                    if scored and all(r in per for r in scored):
                        study.tell(trial, float(np.mean([per[r] for r in scored])))
                    else:
                        study.tell(trial, state=optuna.trial.TrialState.FAIL)
                points += new
                new = []
    except KeyboardInterrupt:  # the tables of every job finished so far (the interrupted round's too), then the interrupt
        write_outputs(dataclasses.replace(config, points=tuple(points + new)).jobs(), Path(out))
        raise
    config = dataclasses.replace(config, points=tuple(points))
    return config, counts | {"table": write_outputs(config.jobs(), Path(out))}


def _recording_of(row: dict[str, Any]) -> str:
    from imubench.pipeline import group_of

    seed = row.get("seed")
    simulated = isinstance(row.get("trial"), str) and bool(row["trial"])
    return group_of(row) + (f" seed {int(seed)}" if simulated and seed is not None and not math.isnan(float(seed)) else "")


def analyse(config: TuneConfig, table: Any) -> dict[str, Any]:
    """The tuning's result from the batch table of its jobs (module docstring): per point its label, parameters,
    error on each recording and mean; each recording's best; the TAGP; the region within the margin; the
    slices through the TAGP; the failures."""
    digits = ".4g" if config.space else "g"
    labels = {json.dumps(dict(p), sort_keys=True): (DEFAULTS if not p else ", ".join(f"{k}={v:{digits}}" if isinstance(v, float) else f"{k}={v}"
                                                                                for k, v in p)) for p in config.points}
    found, failed, recordings = _errors(table)
    errors: dict[str, dict[str, float]] = {k: found.get(k, {}) for k in labels}
    failures = [{"point": labels.get(f["params"], f["params"]), "recording": f["recording"], "error": f["error"]} for f in failed]
    unscored = [r for r in recordings if not any(r in per for per in errors.values())]  # every point failed there
    recordings = [r for r in recordings if r not in unscored]
    points = []
    for key, label in labels.items():
        per = errors.get(key, {})
        complete = all(r in per for r in recordings)
        points.append({"label": label, "params": json.loads(key), "errors_deg": per,
                       "mean_deg": float(np.mean([per[r] for r in recordings])) if complete and recordings else None})
    scored = [p for p in points if p["mean_deg"] is not None]
    if not scored:
        raise ImubenchError("no point of the grid scored every recording: see the failures in results.csv", source=config.source)
    tagp = min(scored, key=lambda p: p["mean_deg"])
    region = [p for p in scored if p["mean_deg"] <= tagp["mean_deg"] + config.margin_deg]
    spread = max(p["mean_deg"] for p in scored) - tagp["mean_deg"]  # what the grid found, for the margin to be read against
    best = {r: min((p for p in points if r in p["errors_deg"]), key=lambda p: p["errors_deg"][r])["label"] for r in recordings}
    ranges = {}
    for name in config.parameters:
        values = sorted({p["params"][name] for p in region if name in p["params"]})
        ranges[name] = [values[0], values[-1]] if values else None
    slices = {}
    for name in config.parameters:
        others = {k: v for k, v in tagp["params"].items() if k != name}
        line = [(p["params"][name], p["mean_deg"], p["errors_deg"]) for p in scored
                if name in p["params"] and (config.space or all(p["params"].get(k) == v for k, v in others.items()))]
        slices[name] = [{"value": v, "mean_deg": m, "errors_deg": e} for v, m, e in sorted(line, key=lambda x: x[0])]
    defaults = next(p for p in points if p["label"] == DEFAULTS)
    # BROAD's group means (its getAveragedRmseValues): each group of recordings' mean error at the TAGP, at the defaults,
    # and of each recording's least error over the grid
    from imubench.pipeline import group_means

    minimum = {r: min(p["errors_deg"][r] for p in points if r in p["errors_deg"]) for r in recordings}
    groups = {"tagp": group_means({r: tagp["errors_deg"][r] for r in recordings}),
              "defaults": group_means({r: defaults["errors_deg"][r] for r in recordings if r in defaults["errors_deg"]}),
              "minimum": group_means(minimum)}
    return {"schema": "imubench-tune", "schema_version": 1, "estimator": config.estimator, "method": config.method,
            "recordings_scored_by": {"simulated trials": "truth (nothing fitted)", "recordings": f"{config.method} ({scoring_kind(config.method)})"
                                                                              + (f", over the mask {config.mask}" if config.mask else "")},
            "fitted_warning": scoring_kind(config.method) == "fitted", "margin_deg": config.margin_deg, "recordings": recordings,
            "points": points, "tagp": tagp, "defaults": defaults, "best_per_recording": best, "region": [p["label"] for p in region],
            "region_ranges": ranges, "spread_deg": spread, "region_informative": len(region) < len(scored), "groups": groups, "slices": slices, "slices_held": not config.space, "failures": failures, "unscored_recordings": unscored,
            "search": ({"sampler": "optuna TPE (constant liar)", **dict(config.search), "space": dict(config.space)} if config.space else None)}


def markdown(result: dict[str, Any]) -> str:
    """The tuning's report: the TAGP against the defaults on each recording, each recording's best, the region."""
    tagp, defaults = result["tagp"], result["defaults"]
    lines = [f"# imubench tune: {result['estimator']}", "",
             f"Total RMS error in degrees; simulated trials scored against their truth, recordings by {result['method']}. "
             f"TAGP (trial-agnostic good parameters, BROAD's): the least mean error over the {len(result['recordings'])} recordings. "
             f"Region: the points within {result['margin_deg']:g} deg of its mean."]
    if result.get("search"):
        sr = result["search"]
        lines += ["", f"Searched by {sr['sampler']}: {sr['trials']} points, seed {sr['seed']}, {sr['batch']} at a time, over "
                  + "; ".join(f"{k} {v['low']:g} to {v['high']:g}{' (log)' if v.get('log') else ''}" if "low" in v else f"{k} in {v['choices']}"
                              for k, v in sr["space"].items()) + "."]
    if result["fitted_warning"]:
        lines += ["", f"**{result['method']} is a fitted method**: it absorbs each filter's mean error, so tuning against it "
                  "rewards a filter for a constant heading error. Tune against the truth, physics or a rig."]
    lines += ["", f"TAGP: **{tagp['label']}**, mean {tagp['mean_deg']:.3f} deg; the defaults: "
              + (f"{defaults['mean_deg']:.3f} deg" if defaults["mean_deg"] is not None else "failed on a recording"), "",
              "| recording | TAGP | defaults | best point | its error |", "| --- | --- | --- | --- | --- |"]
    for r in result["recordings"]:
        best = next(p for p in result["points"] if p["label"] == result["best_per_recording"][r])
        d = defaults["errors_deg"].get(r)
        d_text = "-" if d is None else f"{d:.3f}"
        lines.append(f"| {r} | {tagp['errors_deg'][r]:.3f} | {d_text} | {best['label']} | {best['errors_deg'][r]:.3f} |")
    groups = result.get("groups") or {}
    if len(groups.get("tagp", {})) > 1:  # recordings named in BROAD's scheme: its group means
        lines += ["", "BROAD's group means (each group's recordings weighing alike; minimum: each recording's least error over "
                  "the grid, averaged):", "", "| group | recordings | TAGP | defaults | minimum |", "| --- | --- | --- | --- | --- |"]
        for g, v in groups["tagp"].items():
            d = groups["defaults"].get(g)
            d_text = "-" if d is None or d["n"] != v["n"] else f"{d['mean']:.3f}"
            lines.append(f"| {g} | {v['n']} | {v['mean']:.3f} | {d_text} | {groups['minimum'][g]['mean']:.3f} |")
    n_scored = sum(p["mean_deg"] is not None for p in result["points"])
    lines += ["", f"Within {result['margin_deg']:g} deg of the TAGP's mean: {len(result['region'])} of {n_scored} points, whose "
              f"means span {result['spread_deg']:.3f} deg above the TAGP's"
              + ("" if result["region_informative"] else
                 f" (the margin holds every point: it says nothing here; a margin under {result['spread_deg']:.3f} deg would)")
              + "; each parameter's range there: "
              + "; ".join(f"{k} {v[0]:g} to {v[1]:g}" if v and all(isinstance(x, (int, float)) for x in v) else f"{k} {v}"
                          for k, v in result["region_ranges"].items()), ""]
    lines += ["| point | mean | " + " | ".join(result["recordings"]) + " |", "| --- " * (2 + len(result["recordings"])) + "|"]
    for p in sorted(result["points"], key=lambda p: (p["mean_deg"] is None, p["mean_deg"] or 0.0)):
        mean = "-" if p["mean_deg"] is None else f"{p['mean_deg']:.3f}"
        lines.append(f"| {p['label']} | {mean} | "
                     + " | ".join(f"{p['errors_deg'][r]:.3f}" if r in p["errors_deg"] else "failed" for r in result["recordings"]) + " |")
    if result["unscored_recordings"]:
        lines += ["", "Left out of the TAGP (every point failed there; see below): " + ", ".join(result["unscored_recordings"])]
    if result["failures"]:
        lines += ["", "Failed:", ""] + [f"- {f['point']} on {f['recording']}: {f['error']}" for f in result["failures"]]
    return "\n".join(lines) + "\n"


def draw(result: dict[str, Any], out: Path) -> list[Path]:
    """Per parameter: the mean error (and each recording's) against its value, the others at the TAGP's; the
    band of the region. PNG and PDF in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    from imubench.report.save import save_figure

    written = []
    for name, line in result["slices"].items():
        numeric = [p for p in line if isinstance(p["value"], (int, float)) and not isinstance(p["value"], bool)]
        if len(numeric) < 2:
            continue
        x = np.array([p["value"] for p in numeric], dtype=float)
        fig, ax = plt.subplots(figsize=(7.5, 4.2), layout="constrained")
        many = len(result["recordings"]) > 10
        colours = plt.get_cmap("tab20" if many else "tab10").colors  # distinct up to 20 recordings
        held = result.get("slices_held", True)
        style = "o-" if held else "o"
        for k, r in enumerate(result["recordings"]):
            ax.plot(x, [p["errors_deg"].get(r, np.nan) for p in numeric], style, lw=0.8, ms=3, alpha=0.8, color=colours[k % len(colours)],
                    label=r)
        ax.plot(x, [p["mean_deg"] for p in numeric], "s-" if held else "s", color="black", lw=2, ms=5, label="mean (TAGP's objective)")
        top = result["tagp"]["mean_deg"] + result["margin_deg"]
        ax.axhspan(result["tagp"]["mean_deg"], top, color="0.85", zorder=0, label=f"within {result['margin_deg']:g} deg of the TAGP")
        if result["tagp"]["params"].get(name) is not None:
            ax.axvline(result["tagp"]["params"][name], color="black", ls=":", lw=1, label="TAGP")
        if x.min() > 0 and x.max() / x.min() >= 10:
            ax.set_xscale("log")
            ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))  # 1-2-5 ticks, labelled plainly: readable over any span
            ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.xaxis.set_minor_formatter(NullFormatter())
        others = ", ".join(f"{k}={v:g}" for k, v in result["tagp"]["params"].items() if k != name and isinstance(v, (int, float)))
        subtitle = (f"\n(others at the TAGP: {others})" if others else "") if held else "\n(every point searched; the other parameters vary)"
        ax.set(xlabel=name + (" (log)" if ax.get_xscale() == "log" else ""), ylabel="total RMS error [deg]",
               title=f"{result['estimator']}: error against {name}" + subtitle)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        written += save_figure(fig, out, f"tune_{name}", overwrite=True, tight=False)
        plt.close(fig)
    return written


def run_tune(config_path: str | Path, out: str | Path, *, scheduler: str | None = None, workers: int = 2, force: bool = False,
             progress: Any = None) -> dict[str, Any]:
    """Run a tuning into the folder ``out`` (a batch output: rerun, it skips the finished jobs): the batch tables,
    ``tune.md``, ``tune.json`` and ``figures/tune_<parameter>.png|pdf``. Returns the analysis with the batch's counts."""
    from imubench.experiments.batch import run_jobs
    from imubench.io.results import write_json, write_text

    config = load_tune_config(config_path, force=force)
    if config.space:
        config, ran = search(config, out, scheduler=scheduler, workers=workers, force=force, progress=progress)
    else:
        ran = run_jobs(config.jobs(), out, scheduler=scheduler, workers=workers, force=force, progress=progress)
    result = analyse(config, ran["table"])
    out = Path(out)
    write_json(result, out / "tune.json", overwrite=True)
    write_text(markdown(result), out / "tune.md", overwrite=True)
    draw(result, out / "figures")
    return result | {"jobs": ran["jobs"], "run": ran["run"], "skipped": ran["skipped"], "failed": ran["failed"]}
