"""The one evaluation path: the CLI, the Python pipeline and the batch runner give the same result;
alignment methods are registry entries; options a method cannot take are refused."""

import dataclasses
import json
import re

import numpy as np
import pandas as pd
import pytest
from conftest import REPO, simulated_folder

from imubench.cli.main import build_parser, main
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries
from imubench.experiments.batch import load_config, run_batch
from imubench.pipeline import evaluation as ev
from imubench.pipeline.loading import load_session
from imubench.sync import Alignment


def _strip(value):
    """A result document without run times (which differ from run to run)."""
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in ("runtime_s", "timing_s")}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


@pytest.fixture(scope="module")
def sim_d(tmp_path_factory):
    return simulated_folder(tmp_path_factory, "D", 4)


def test_cli_python_and_batch_give_the_same_result(sim_d, tmp_path):
    # the CLI
    cli_json = tmp_path / "cli.json"
    assert main(["-q", "score", str(sim_d), "--filter", "wb3", "--method", "fast", "--json", str(cli_json)]) == 0
    cli = _strip(json.loads(cli_json.read_text()))
    # the Python pipeline, through the same JSON writer (NaN -> null)
    from imubench.io.results import write_json

    result = ev.evaluate(load_session(sim_d, raw=True), method="fast", estimator="wb3")
    write_json(result.as_dict(), tmp_path / "py.json")
    python = _strip(json.loads((tmp_path / "py.json").read_text()))
    assert cli == python
    assert set(python["devices"]) == {"wb3", "ic3"} and python["devices"]["wb3"]["alignment"]["method"] == "fast"
    # a one-job batch over the same recording folder
    config = tmp_path / "grid.toml"
    config.write_text(f'recordings = ["{sim_d.name}"]\nestimators = ["wb3"]\nmethods = ["fast"]\n')
    (tmp_path / sim_d.name).symlink_to(sim_d)
    run_batch(config, tmp_path / "batch", workers=1)
    table = pd.read_parquet(tmp_path / "batch" / "results.parquet").set_index("device")
    assert sorted(table.index) == ["ic3", "wb3"] and table["error"].isna().all()
    for name, dev in python["devices"].items():
        row = table.loc[name]
        yaw = dev["rms_deg"]["yaw"]  # null: trial D is single-axis, and a fitted split leaves the axes undefined
        assert row["total_rmse_deg"] == dev["total_rmse_deg"] and (np.isnan(row["rms_yaw_deg"]) if yaw is None else row["rms_yaw_deg"] == yaw)
        assert row["heading_rmse_deg"] == dev["heading_rmse_deg"] and row["true_total_rmse_deg"] == dev["true_errors"]["total_rmse_deg"]


def test_a_simulated_trial_job_equals_the_pipeline_on_the_simulation():
    from imubench.experiments.batch import Job, run_job
    from imubench.sim import load_trial, simulate

    [row] = run_job(Job("D", 4, "wb3", (), "truth"))
    result = ev.evaluate(ev.Session.from_simulation(simulate(load_trial("D"), 4), ("wb3",)), method="truth", estimator="wb3")
    e = result.devices["wb3"].errors
    assert row["error"] is None and row["device"] == "wb3"
    assert (row["total_rmse_deg"], row["rms_roll_deg"], row["true_total_rmse_deg"]) == (e.total_rmse_deg, e.rms_roll_deg, e.total_rmse_deg)


def test_the_scored_samples_are_what_the_metrics_are_computed_from(sim_d):
    from imubench.measures.metrics import attitude_errors

    result = ev.evaluate(load_session(sim_d, raw=True), method="truth", estimator="wb3", mask=[(5.0, 30.0)])
    whole = ev.evaluate(load_session(sim_d, raw=True), method="truth", estimator="wb3")
    for name, dev in result.devices.items():
        s = dev.samples
        assert s.t_s.min() >= 5.0 and s.t_s.max() <= 30.0 and len(s.t_s) == dev.errors.n_samples
        same = lambda a, b: repr(a) == repr(b)  # noqa: E731 - dataclass equality, with a NaN interval equal to itself
        # every measure of the mask's samples, but the settling: of all the device's output, from its first sample
        assert same(dataclasses.replace(attitude_errors(s.q_ref_wxyz, s.q_dev_wxyz, t_s=s.t_s, nees_values=s.nees),
                                        settling=whole.devices[name].errors.settling), dev.errors)
        ts = dev.true_samples
        assert same(dataclasses.replace(attitude_errors(ts.q_ref_wxyz, ts.q_dev_wxyz, t_s=ts.t_s, nees_values=ts.nees),
                                        settling=whole.devices[name].true_errors.settling), dev.true_errors)
        assert (dev.errors.consistency is not None) == (s.nees is not None) == dev.source.startswith("wb3 of "), dev.source
        assert dev.true_alignment is dev.alignment  # method truth: the alignment is the truth
    assert result.reference is not None and len(result.reference) == result.n_reference


def _flat(doc: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in doc.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, list):
            out.update(_flat(dict(enumerate(v)), f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = float("nan") if v is None else v  # null in the JSON: NaN, which approx(nan_ok) matches
    return out


def test_a_registered_method_is_one_entry_everywhere(sim_d, tmp_path):
    """A method added to the registry is scored by the pipeline, offered by the CLI and accepted by batch."""

    from imubench.sync import methods as sm

    def unaligned(request: sm.AlignRequest) -> sm.Fit:
        return sm.Fit(Alignment([1.0, 0, 0, 0], [1.0, 0, 0, 0], 0.0, 0.0, "identity"), details="nothing fitted")

    sm.register(sm.AlignMethod("identity", "the identity alignment", unaligned))
    try:
        session = load_session(sim_d)  # the InertiaCube3's attitude only
        same = ev.evaluate(session, method="identity")
        plain = ev.evaluate(session, method="none")
        # equal to rounding: applying an alignment renormalises the quaternions (a last-bit change)
        assert _flat(same.devices["ic3"].errors.as_dict()) == pytest.approx(_flat(plain.devices["ic3"].errors.as_dict()), rel=1e-12, abs=1e-12, nan_ok=True)
        assert same.devices["ic3"].details == "nothing fitted"
        assert "identity" in build_parser().parse_args(["score", str(sim_d), "--method", "identity"]).method
        config = tmp_path / "g.toml"
        config.write_text('trials = ["D"]\nestimators = ["wb3"]\nmethods = ["identity"]\n')
        assert [j.method for j in load_config(config)] == ["identity"]
        with pytest.raises(ImubenchError, match="registered already"):
            sm.register(sm.AlignMethod("identity", "again", unaligned))
        with pytest.raises(ImubenchError, match="registered already"):
            sm.register(sm.AlignMethod("fast", "a built-in name", unaligned))
    finally:
        sm.METHODS.remove("identity")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"method": "ga-dtw", "options": ev.AlignOptions(held={})}, "need a method that estimates"),
    ({"method": "none", "options": ev.AlignOptions(fit_on=[(0.0, 10.0)])}, "fit_on needs a method that fits"),
    ({"method": "fast", "options": ev.AlignOptions(fit_on="movement")}, "START:END"),
    ({"method": "fast", "options": ev.AlignOptions(body_from="gyro")}, "body_from gyro needs raw-IMU devices"),
    ({"method": "truth", "options": ev.AlignOptions(body_from="gyro")}, "body_from gyro needs a method that uses it"),
    ({"method": "fast", "options": ev.AlignOptions(hold="sideways")}, "hold: expected"),
    ({"method": "fast", "options": ev.AlignOptions(settings=1.0)}, "expected FastSettings"),
    ({"method": "nosuch"}, "unknown alignment method 'nosuch'"),
    ({"method": "none", "params": {"beta": 0.1}}, r"estimator parameters \(params\) need an estimator"),
])
def test_options_a_method_cannot_take_are_refused(sim_d, kwargs, match):
    with pytest.raises(ImubenchError, match=match):
        ev.evaluate(load_session(sim_d), **kwargs)


def test_raw_devices_need_an_estimator_and_held_alignments_every_device(sim_d):
    session = load_session(sim_d, raw=True)
    with pytest.raises(ImubenchError, match="device 'wb3' is raw IMU data"):
        ev.evaluate(session, method="fast")
    held = {"ic3": Alignment([1.0, 0, 0, 0], [1.0, 0, 0, 0], 0.0, 0.0, "saved")}
    with pytest.raises(ImubenchError, match=re.escape("none for device(s) ['wb3']")):
        ev.evaluate(session, method="fast", estimator="wb3", options=ev.AlignOptions(held=held))
    no_truth = ev.Session(session.reference, {"ic3": session.devices["ic3"]})
    with pytest.raises(ImubenchError, match="needs a simulated recording"):
        ev.evaluate(no_truth, method="truth")


def test_held_rotations_are_kept_and_only_the_clock_is_estimated(sim_d):
    session = load_session(sim_d)
    truth = ev.evaluate(session, method="truth").devices["ic3"].alignment
    moved = Alignment(truth.q_world, truth.q_body, truth.offset_s + 0.2, 0.0, "saved")
    dev = ev.evaluate(session, method="fast", options=ev.AlignOptions(held={"ic3": moved})).devices["ic3"]
    assert rot.angle_between(dev.alignment.q_world, truth.q_world) < 1e-12
    assert rot.angle_between(dev.alignment.q_body, truth.q_body) < 1e-12
    assert abs(dev.alignment.offset_s - truth.offset_s) < 0.02  # the clock is this recording's own
    body_only = ev.evaluate(session, method="fast", options=ev.AlignOptions(held={"ic3": moved}, hold="body")).devices["ic3"]
    assert rot.angle_between(body_only.alignment.q_body, truth.q_body) < 1e-12
    # the fitted q_world takes in the InertiaCube3's own mean error (1.0 deg on seed 4), never more than its whole error
    true_total = ev.evaluate(session, method="truth").devices["ic3"].errors.total_rmse_deg
    assert np.degrees(rot.angle_between(body_only.alignment.q_world, truth.q_world)) < min(true_total, 1.5)


def test_fit_on_reports_in_sample_and_held_out_errors(sim_d):
    result = ev.evaluate(load_session(sim_d), method="fast", options=ev.AlignOptions(fit_on=[(0.0, 20.0)]))
    cv = result.devices["ic3"].cross_validation
    assert cv.fit_on_s == ((0.0, 20.0),) and result.devices["ic3"].as_dict()["cross_validation"]["fit_on_s"] == [[0.0, 20.0]]
    n_in, n_out = cv.in_sample.n_samples, cv.held_out.n_samples
    assert n_in + n_out == result.devices["ic3"].errors.n_samples and n_in > 0 and n_out > 0
    total = result.devices["ic3"].errors.total_rmse_deg
    pooled = np.sqrt((n_in * cv.in_sample.total_rmse_deg ** 2 + n_out * cv.held_out.total_rmse_deg ** 2) / (n_in + n_out))
    assert pooled == pytest.approx(total, rel=1e-12)


def test_an_attitude_only_session_from_python_objects():
    t = np.linspace(0, 10, 1001)
    q = rot.from_rotvec(np.column_stack([np.sin(t), np.cos(2 * t), 0.3 * t]))
    err = rot.from_rotvec([[0.0, 0.0, np.radians(1.5)]])
    session = ev.Session(AttitudeSeries(t, q, "w", "b"), {"d": AttitudeSeries(t, rot.multiply(err, q), "w", "b")})
    assert ev.evaluate(session).devices["d"].errors.heading_rmse_deg == pytest.approx(1.5, abs=1e-9)


def test_each_method_is_called_through_its_registry_entry_only():
    """An alignment algorithm is called by its own METHOD entry (the one adapter, in the module that defines the
    method) and by tests only; the truth's alignment by the pipeline only: nothing else dispatches."""
    allowed = {"align_fast": "src/imubench/sync/fast.py", "align_ga_dtw": "src/imubench/sync/ga_dtw.py",
               "align_physics": "src/imubench/sync/physics/method.py", "align_rig": "src/imubench/sync/calibrate.py",
               "alignment_from_truth": "src/imubench/pipeline/evaluation.py"}
    calls = re.compile(r"(?<!def )\b(" + "|".join(allowed) + r")\(")
    found, seen = [], set()
    for folder in ("src", "hwdrivers", "bench"):
        for path in (REPO / folder).rglob("*.py"):
            rel = path.relative_to(REPO).as_posix()
            for i, line in enumerate(path.read_text().splitlines(), 1):
                for name in calls.findall(line):
                    seen.add(name)
                    if allowed[name] != rel:
                        found.append(f"{rel}:{i} calls {name}")
    assert found == [] and seen == set(allowed)


def test_a_result_says_where_its_time_went(sim_d, tmp_path):
    """The score JSON's provenance.timing_s: every stage that ran, in order, each a non-negative wall time, summing
    to no more than the whole command's."""
    import json
    import time

    from imubench.cli.main import main

    out = tmp_path / "s.json"
    start = time.perf_counter()
    assert main(["-q", "score", str(sim_d), "--filter", "wb3", "--method", "fast", "--json", str(out),
                 "--samples", str(tmp_path / "s.csv")]) == 0
    whole = time.perf_counter() - start
    timing = json.loads(out.read_text())["provenance"]["timing_s"]
    assert list(timing) == ["read reference", "markers", "read wb3", "read ic3", "estimator set-up", "digests", "estimate", "health",
                            "align", "score", "absolute", "write samples"]
    assert all(v >= 0 for v in timing.values())
    # a long reference is read (and its markers fitted) by a forked process while the devices are read: those
    # stages overlap, the rest do not
    beside = ("read wb3", "read ic3", "estimator set-up")
    reading = max(timing["read reference"] + timing["markers"], sum(timing[k] for k in beside))
    assert reading + sum(v for k, v in timing.items() if k not in ("read reference", "markers", *beside)) <= whole


def _same_session(a, b) -> bool:
    import dataclasses

    def same(x, y) -> bool:
        if dataclasses.is_dataclass(x):
            return type(x) is type(y) and all(same(getattr(x, f.name), getattr(y, f.name)) for f in dataclasses.fields(x)
                                              if f.name != "timing_s")
        if isinstance(x, np.ndarray):
            return isinstance(y, np.ndarray) and x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True)
        if hasattr(x, "items"):
            return hasattr(y, "items") and list(x) == list(y) and all(same(x[k], y[k]) for k in x)
        if isinstance(x, (list, tuple)):
            return type(x) is type(y) and len(x) == len(y) and all(same(u, v) for u, v in zip(x, y))
        return x == y

    return same(a, b)


def test_a_reference_read_by_a_forked_process_is_the_one_read_here_and_its_error_arrives(sim_d, tmp_path, monkeypatch):
    import shutil

    from imubench.io import parallel

    monkeypatch.setattr(parallel, "PARALLEL_BYTES", 10**12)
    here = load_session(sim_d, raw=True)
    forked = []
    real_in_child = parallel.in_child
    monkeypatch.setattr(parallel, "in_child", lambda job, what: forked.append(what) or real_in_child(job, what=what))
    monkeypatch.setattr(parallel, "can_fork", lambda: True)  # whatever threads other tests left running
    monkeypatch.setattr(parallel, "PARALLEL_BYTES", 0)
    there = load_session(sim_d, raw=True)
    assert len(forked) == 1 and "vicon.csv" in forked[0]
    assert _same_session(here, there) and list(there.timing_s) == list(here.timing_s)
    assert list(there.timing_s)[:2] == ["read reference", "markers"]
    # the child's error is the one an unforked read raises, naming the file and its line
    bad = tmp_path / "bad"
    shutil.copytree(sim_d, bad)
    lines = (bad / "vicon.csv").read_text().splitlines(keepends=True)
    lines[40] = "x" + lines[40]
    (bad / "vicon.csv").write_text("".join(lines))
    with pytest.raises(ImubenchError) as in_child:
        load_session(bad, raw=True)
    monkeypatch.setattr(parallel, "PARALLEL_BYTES", 10**12)
    with pytest.raises(ImubenchError) as at_home:
        load_session(bad, raw=True)
    assert len(forked) == 2 and str(in_child.value) == str(at_home.value) and "vicon.csv" in str(in_child.value)
    # a bad reference is said before a bad device, as it is read first
    (bad / "ic3.ic3.csv").write_text("not a log\n")
    for size in (0, 10**12):
        monkeypatch.setattr(parallel, "PARALLEL_BYTES", size)
        with pytest.raises(ImubenchError) as both:
            load_session(bad, raw=True)
        assert str(both.value) == str(at_home.value)


def test_devices_fitted_and_scored_a_thread_each_give_the_bits_of_one_after_the_other(sim_d, tmp_path, monkeypatch):
    """evaluate() fits the devices and their absolute alignments, and scores the devices, a thread each
    (core.threads.in_threads): the result is the one of one job after the other, to the last bit."""
    import os

    from imubench.io.results import write_json

    session = load_session(sim_d, raw=True)
    docs = {}
    for cores in (1, 4):
        monkeypatch.setattr(os, "cpu_count", lambda: cores)
        for method in ("fast", "truth"):
            write_json(ev.evaluate(session, method=method, estimator="wb3").as_dict(), tmp_path / f"{method}{cores}.json")
            docs[method, cores] = _strip(json.loads((tmp_path / f"{method}{cores}.json").read_text()))
    assert docs["fast", 1] == docs["fast", 4] and docs["truth", 1] == docs["truth", 4]
    assert docs["fast", 1]["devices"]["wb3"]["absolute"]["method"] == "physics"  # the absolute fit ran beside the fast ones


def test_jobs_in_threads_give_their_results_in_order_and_the_first_jobs_error():
    import threading
    import time

    from imubench.core.threads import in_threads

    names = []

    def job(k: int, wait_s: float, fail: bool = False):
        def run():
            time.sleep(wait_s)
            names.append(threading.current_thread().name)
            if fail:
                raise ImubenchError(f"job {k} failed")
            return k, in_threads([lambda: threading.current_thread().name])[0]  # no pool within a pool: run in its thread
        return run

    done = in_threads([job(0, 0.05), job(1, 0.0), job(2, 0.01)])
    assert [k for k, _ in done] == [0, 1, 2] and all(inner.startswith("imubench-jobs") for _, inner in done)
    with pytest.raises(ImubenchError, match="job 0 failed"):  # job 1 fails first in time, job 0 first in order
        in_threads([job(0, 0.05, fail=True), job(1, 0.0, fail=True)])
    assert in_threads([job(3, 0.0)], enabled=True)[0][1] == threading.current_thread().name  # one job: here
    assert in_threads([job(4, 0.0), job(5, 0.0)], enabled=False)[1][1] == threading.current_thread().name


def test_the_library_speaks_of_its_own_arguments_and_the_command_line_names_the_flag(sim_d, capsys):
    """A Python caller reads the argument names of the function it called (the error names ``estimator``, and no flag);
    the command line turns the option into the flag that sets it."""
    with pytest.raises(ImubenchError) as info:
        ev.evaluate(load_session(sim_d), method="none", params={"beta": 0.1})
    assert info.value.option == "estimator" and "--" not in str(info.value)
    assert main(["score", str(sim_d), "--method", "none", "--param", "beta=0.1"]) == 2
    assert "need an estimator to run them (--filter NAME)" in capsys.readouterr().err

