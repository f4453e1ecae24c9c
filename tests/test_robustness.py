"""Regression tests for the robustness audit (issue 14): inputs, paths and atomic outputs."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import simulated_folder

from imubench import io
from imubench.cli.main import main
from imubench.core.errors import ImubenchError
from imubench.io.manifest import read_manifest
from imubench.io.results import new_folder, write_json, write_text
from imubench.io.truth import read_truth


@pytest.fixture(scope="module")
def folder_a(tmp_path_factory):
    return simulated_folder(tmp_path_factory, "A", 0)


def test_a_named_pipe_is_refused_without_opening_it(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    # opening a FIFO for reading blocks until a writer comes: refusing it must not open it
    with pytest.raises(ImubenchError, match="named pipe") as err:
        io.read(fifo)
    assert str(fifo) in str(err.value)
    with pytest.raises(ImubenchError, match="named pipe"):
        io.read_json(fifo)
    with pytest.raises(ImubenchError, match="folder"):
        io.read(tmp_path)


@pytest.mark.parametrize("what", ["manifest", "truth", "alignment"])
def test_deeply_nested_json_is_the_project_error(tmp_path, folder_a, what):
    deep = "[" * 100_000 + "]" * 100_000
    if what == "alignment":
        path = tmp_path / "saved.json"
        path.write_text(deep)
        code = main(["-q", "score", str(folder_a), "--only", "ic3", "--method", "fast", "--alignment", str(path)])
        assert code == 2
        return
    target = folder_a / ("manifest.json" if what == "manifest" else "truth.json")
    copy = tmp_path / "rec"
    copy.mkdir()
    for f in folder_a.iterdir():
        (copy / f.name).write_bytes(f.read_bytes())
    (copy / target.name).write_text(deep)
    with pytest.raises(ImubenchError, match="nested too deeply") as err:
        read_manifest(copy) if what == "manifest" else read_truth(copy)
    assert target.name in str(err.value)


@pytest.mark.parametrize("key,value", [("offset_s", "0.5"), ("offset_s", None), ("drift_ppm", True),
                                       ("q_body_wxyz", "1,0,0,0"), ("q_world_wxyz", [1, 0, 0]), ("q_body_wxyz", [0, 0, 0, 0])])
def test_truth_values_of_the_wrong_type_name_the_truth_file(tmp_path, folder_a, key, value):
    doc = json.loads((folder_a / "truth.json").read_text())
    doc["devices"]["ic3"][key] = value
    path = tmp_path / "truth.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ImubenchError, match=f"devices.ic3.{key}") as err:
        read_truth(path)
    assert "truth.json" in str(err.value)


@pytest.mark.parametrize("file", ["../vicon.csv", "/etc/passwd", "sub/../../x.csv"])
def test_manifest_paths_stay_inside_the_folder(tmp_path, folder_a, file):
    rec = tmp_path / "rec"
    rec.mkdir()
    doc = json.loads((folder_a / "manifest.json").read_text())
    doc["reference"]["file"] = file
    (rec / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(ImubenchError, match="outside the recording folder") as err:
        read_manifest(rec)
    assert "manifest.json" in str(err.value)
    read_manifest(rec, allow_outside=True)  # the option lets it through


def test_a_symlink_in_the_manifest_pointing_out_is_refused(tmp_path, folder_a):
    rec = tmp_path / "rec"
    rec.mkdir()
    (rec / "manifest.json").write_bytes((folder_a / "manifest.json").read_bytes())
    (rec / "vicon.csv").symlink_to(folder_a / "vicon.csv")
    with pytest.raises(ImubenchError, match="outside"):
        read_manifest(rec)


def test_writers_never_follow_a_planted_symlink(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "result.json"
    # every name the old writers used for their temporary file, planted
    for name in (".result.json.part.json", ".result.json.part"):
        (tmp_path / name).symlink_to(victim)
    write_json({"a": 1}, out)
    assert victim.read_text() == "precious"
    assert json.loads(out.read_text()) == {"a": 1}
    # an existing symlink as the target is replaced by the file, its target left alone
    link = tmp_path / "link.md"
    link.symlink_to(victim)
    write_text("new", link, overwrite=True)
    assert victim.read_text() == "precious" and not link.is_symlink() and link.read_text() == "new"
    assert oct(out.stat().st_mode & 0o777) != oct(0o600)  # the usual permissions, not mkstemp's


def test_a_failed_multi_file_output_leaves_the_old_folder_whole(tmp_path):
    out = tmp_path / "out"
    with new_folder(out, marker="manifest.json") as tmp:
        (tmp / "manifest.json").write_text("{}")
        (tmp / "old.csv").write_text("old")
    with pytest.raises(RuntimeError), new_folder(out, overwrite=True, marker="manifest.json") as tmp:
        (tmp / "manifest.json").write_text('{"new": 1}')
        raise RuntimeError("killed")
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "old.csv"]
    assert (out / "manifest.json").read_text() == "{}"
    with new_folder(out, overwrite=True, marker="manifest.json") as tmp:
        (tmp / "manifest.json").write_text('{"new": 1}')
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json"]  # nothing stale is left
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temporary folder is left


def test_force_never_replaces_a_folder_that_is_not_imubench_output(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    (home / "thesis.tex").write_text("years of work")
    assert main(["-q", "simulate", "A", "--out", str(home), "--force"]) == 2
    assert (home / "thesis.tex").read_text() == "years of work"


def test_simulate_force_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "A"
    assert main(["-q", "simulate", "A", "--out", str(out), "--set", "wb3.bits=16"]) == 0
    assert (out / "wb3.imu.csv").exists()
    assert main(["-q", "simulate", "A", "--out", str(out), "--force"]) == 0
    assert (out / "wb3.can.csv").exists() and not (out / "wb3.imu.csv").exists()  # no stale file of the old run


def test_simulate_killed_while_writing_leaves_the_old_folder(tmp_path, monkeypatch):
    from imubench.io import ic3_log

    out = tmp_path / "A"
    assert main(["-q", "simulate", "A", "--out", str(out), "--seed", "1"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(ic3_log, "write", killed)
    with pytest.raises(KeyboardInterrupt):
        main(["-q", "simulate", "A", "--out", str(out), "--seed", "2", "--force"])
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize("argv,message", [
    (["simulate", "A", "--out", "{file}", "--force"], "expected a folder, found a file"),
    (["estimate", "{raw}", "--filter", "wb3", "--out", "{dir}", "--force"], "expected a file name, found a folder"),
    (["score", "{rec}", "--method", "ga-dtw", "--only", "ic3", "--json", "{file}/x.json"], "is a file"),
])
def test_output_paths_are_checked_before_any_work(tmp_path, folder_a, monkeypatch, capsys, argv, message):
    from imubench.cli import estimate as estimate_command
    from imubench.cli import score as score_command

    (tmp_path / "f.txt").write_text("x")
    (tmp_path / "d").mkdir()
    names = {"file": tmp_path / "f.txt", "dir": tmp_path / "d", "missing": tmp_path / "missing",
             "rec": folder_a, "raw": f"{folder_a / 'wb3.can.csv'}"}

    def no_work(*args, **kwargs):
        raise AssertionError("the work started before the output path was checked")

    monkeypatch.setattr(score_command, "evaluate", no_work)
    monkeypatch.setattr(estimate_command, "load_imu", no_work)
    assert main(["-q", *[a.format(**names) for a in argv]]) == 2
    assert message in capsys.readouterr().err


def test_broad_sampling_rate_must_be_plausible(tmp_path):
    import h5py

    src = sorted((Path(__file__).parents[1] / "data" / "broad").glob("*.hdf5"))[0]
    for rate in (1e308, 1e-300):
        path = tmp_path / f"r{rate:g}.hdf5"
        path.write_bytes(src.read_bytes())
        with h5py.File(path, "r+") as f:
            f.attrs["sampling_rate"] = rate
        with pytest.raises(ImubenchError, match="sampling_rate") as err:
            io.read(path)
        assert path.name in str(err.value)


@pytest.fixture(scope="module")
def session_a():
    from imubench.pipeline.evaluation import Session
    from imubench.sim import load_trial, simulate

    return Session.from_simulation(simulate(load_trial("A"), 0))


@pytest.mark.parametrize("method,device", [("fast", "wb3"), ("fast", "ic3"), ("physics", "wb3")])
@pytest.mark.parametrize("where", ["device", "both"])
def test_epoch_timestamps_give_the_same_clock_and_score(session_a, method, device, where):
    import dataclasses

    from imubench.pipeline.evaluation import evaluate

    shift = 1.7e9

    def moved(series):
        if isinstance(series, type(session_a.reference)):
            return dataclasses.replace(series, t_s=series.t_s + shift, gap_t_s=series.gap_t_s + shift)
        return dataclasses.replace(series, t_s=series.t_s + shift)

    plain = dataclasses.replace(session_a, devices={device: session_a.devices[device]}, truth=None)
    epoch = dataclasses.replace(plain, devices={device: moved(plain.devices[device])},
                                reference=moved(plain.reference) if where == "both" else plain.reference)
    a = evaluate(plain, method=method, estimator="wb3").devices[device]
    b = evaluate(epoch, method=method, estimator="wb3").devices[device]
    k = 1 + b.alignment.drift_ppm * 1e-6
    # the same clock line: the epoch offset, moved back to the zero-based times
    back = b.alignment.offset_s + k * shift - (shift if where == "both" else 0.0)
    assert abs(back - a.alignment.offset_s) < 2e-6
    assert abs(b.alignment.drift_ppm - a.alignment.drift_ppm) < 0.05
    assert b.alignment.uncertainty["drift_ppm"] == pytest.approx(a.alignment.uncertainty["drift_ppm"], rel=1e-3)
    assert b.errors.total_rmse_deg == pytest.approx(a.errors.total_rmse_deg, abs=1e-4)


def test_a_device_from_another_recording_is_a_failed_alignment(tmp_path_factory, tmp_path, folder_a, capsys):
    d = simulated_folder(tmp_path_factory, "D", 0)
    rec = tmp_path / "mixed"
    rec.mkdir()
    (rec / "vicon.csv").write_bytes((folder_a / "vicon.csv").read_bytes())
    (rec / "ic3.ic3.csv").write_bytes((d / "ic3.ic3.csv").read_bytes())
    (rec / "manifest.json").write_text(json.dumps({
        "schema": "imubench-recording", "schema_version": 1, "reference": {"file": "vicon.csv"},
        "devices": {"ic3": {"file": "ic3.ic3.csv", "kind": "attitude"}}}))
    out = tmp_path / "score.json"
    assert main(["score", str(rec), "--method", "fast", "--json", str(out)]) == 3
    printed = capsys.readouterr()
    assert "failed" in printed.out and "alignment failed for ic3" in printed.err
    doc = json.loads(out.read_text())["devices"]["ic3"]
    assert doc["status"] == "failed" and doc["alignment"]["status"] == "failed"
    assert any(r.startswith("peak_correlation") for r in doc["alignment"]["failure"])
    assert doc["total_rmse_deg"] is None and doc["unreliable"]["total_rmse_deg"] > 10
    # the same device in its own recording passes
    assert main(["-q", "score", str(d), "--method", "fast", "--only", "ic3"]) == 0
    # a failed alignment cannot be reused
    with pytest.raises(ImubenchError, match="failed"):
        from imubench.pipeline.loading import load_alignments

        load_alignments(out, ["ic3"])


@pytest.fixture(scope="module")
def saturated_b(tmp_path_factory):
    out = tmp_path_factory.mktemp("sat") / "B"
    assert main(["-q", "simulate", "B", "--out", str(out), "--set", "wb3.gyro_range_deg_s=[300, 300, 200]"]) == 0
    return out


def test_a_saturated_gyro_is_flagged_and_masked_on_request(saturated_b, tmp_path, capsys):
    out = tmp_path / "s.json"
    code = main(["score", str(saturated_b), "--only", "wb3", "--filter", "wb3", "--method", "fast", "--json", str(out)])
    printed = capsys.readouterr().out
    assert "saturation: gyro stuck at its extreme" in printed
    # the terminal shows that it may be left out, and how (rich's markup would swallow a bare "[maskable]")
    assert "[maskable]" in printed and "[maskable]: --mask-unhealthy leaves its spans out" in printed
    health = json.loads(out.read_text())["data_health"]
    sat = [f for f in health if f["check"] == "saturation" and f["stream"] == "wb3 (raw)"]
    assert len(sat) == 1 and sat[0]["count"] > 100 and sat[0]["maskable"] and not sat[0]["masked"]
    flagged = json.loads(out.read_text())["devices"]["wb3"]
    masked_json = tmp_path / "m.json"
    assert main(["-q", "score", str(saturated_b), "--only", "wb3", "--filter", "wb3", "--method", "fast", "--mask-unhealthy",
                 "--json", str(masked_json)]) == 0  # masked out, the rest is a score
    doc = json.loads(masked_json.read_text())
    assert [f["masked"] for f in doc["data_health"] if f["check"] == "saturation"] == [True]
    masked = doc["devices"]["wb3"]
    n = lambda d: d["n_samples"]  # noqa: E731
    assert n(masked) < n(flagged)
    # the saturated spans are where the error is: leaving them out of the fit and the score lowers the true error
    assert masked["true_errors"]["total_rmse_deg"] < flagged["true_errors"]["total_rmse_deg"] - 0.3
    assert "total_rmse_deg" in masked["absolute"]  # physics still measures it (it fits the raw sensors)
    assert code == 0  # flagged, not failed: the fit with the saturated spans in passes its acceptance test too


def test_clean_recordings_have_no_findings(folder_a, tmp_path_factory):
    """Trials A-D and the undisturbed BROAD trials (02, 07): nothing found but BROAD's known clock (docs/results.md)."""
    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    broad = [Path(__file__).parents[1] / "data" / "broad" / f"{name}.hdf5" for name in ("02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B")]
    folders = [folder_a] + [simulated_folder(tmp_path_factory, trial, seed) for trial, seed in (("B", 3), ("C", 3), ("D", 4))]
    for session in ([load_session(f, raw=True) for f in folders]
                    + [load_session(reference=f"{b}#optical", devices=[("imu", f"{b}#imu")], raw=True) for b in broad]):
        result = evaluate(session, method="fast", estimator="vqf9d")
        # a BROAD file's one finding is about the dataset's synchronisation (its optical stream 1/240 s early), on the reference
        assert [f.check for f in result.health if f.check != "reference_clock"] == [], [f.line() for f in result.health]
        assert [f.stream for f in result.health] == ([] if session.reference.clock != "broad" else ["reference"])


def _cut(src, dst, fraction=0.5):
    text = src.read_text()
    cut = int(len(text) * fraction)
    while text[cut - 1] in "\n,":  # inside a number
        cut += 1
    dst.write_text(text[:cut])


@pytest.mark.parametrize("name", ["ic3.ic3.csv", "vicon.csv", "wb3.can.csv"])
def test_a_file_cut_mid_way_is_flagged(folder_a, tmp_path, name):
    rec = tmp_path / "rec"
    rec.mkdir()
    for f in folder_a.iterdir():
        (rec / f.name).write_bytes(f.read_bytes())
    _cut(folder_a / name, rec / name)
    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    result = evaluate(load_session(rec, raw=True), method="truth", estimator="wb3")
    cut = [f for f in result.health if f.check == "truncated"]
    assert len(cut) == 1 and "cut short" in cut[0].message
    assert cut[0].stream == {"ic3.ic3.csv": "ic3", "vicon.csv": "reference", "wb3.can.csv": "wb3"}[name]


@pytest.mark.parametrize("value,match", [("200", r"within \[-90, 90\]"), ("1e308", r"within \[-90, 90\]"), ("-95.5", "pitch")])
def test_inertiacube_angles_out_of_range_are_refused(folder_a, tmp_path, value, match):
    lines = (folder_a / "ic3.ic3.csv").read_text().splitlines()
    k = next(i for i, t in enumerate(lines) if t.startswith("host_time_s")) + 10
    cells = lines[k].split(",")
    cells[2] = value
    lines[k] = ",".join(cells)
    path = tmp_path / "x.ic3.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ImubenchError, match=match) as err:
        io.read(path)
    assert err.value.line == k + 1 and str(path) in str(err.value)


def test_inertiacube_angles_in_radians_are_flagged(folder_a, tmp_path):
    lines = (folder_a / "ic3.ic3.csv").read_text().splitlines()
    start = next(i for i, t in enumerate(lines) if t.startswith("host_time_s"))
    rows = []
    for t in lines[start + 1:]:
        c = t.split(",")
        rows.append(",".join([c[0], *(repr(float(np.radians(float(v)))) for v in c[1:])]))
    path = tmp_path / "rad.ic3.csv"
    path.write_text("\n".join(lines[: start + 1] + rows) + "\n")
    found = io.read(path).metadata["findings"]
    assert [f["check"] for f in found] == ["units"] and "radians" in found[0]["message"]
    assert "findings" not in io.read(folder_a / "ic3.ic3.csv").metadata


def _with_cell(src, dst, k, column, value):
    """``src`` copied to ``dst`` with cell ``column`` of its 0-based line ``k`` (negative: from the end) set to ``value``;
    returns the 0-based line changed."""
    lines = src.read_text().splitlines()
    k = k % len(lines)
    cells = lines[k].split(",")
    cells[column] = value
    lines[k] = ",".join(cells)
    dst.write_text("\n".join(lines) + "\n")
    return k


def test_a_vicon_coordinate_far_outside_any_room_is_refused(folder_a, tmp_path):
    lines = (folder_a / "vicon.csv").read_text().splitlines()
    path = tmp_path / "v.csv"
    k = _with_cell(folder_a / "vicon.csv", path, next(i for i, t in enumerate(lines) if t.startswith("Frame,")) + 20, 3, "1e12")
    with pytest.raises(ImubenchError, match="capture") as err:
        io.read(path)
    assert err.value.line == k + 1


@pytest.mark.parametrize("rate", ["1e-300", "1e300"])
def test_a_vicon_frame_rate_out_of_range_is_refused(folder_a, tmp_path, rate):
    lines = (folder_a / "vicon.csv").read_text().splitlines()
    k = next(i for i, t in enumerate(lines) if t.strip(",") == "Trajectories") + 1
    lines[k] = rate
    path = tmp_path / "v.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ImubenchError, match="frame rate") as err:
        io.read(path)
    assert err.value.line == k + 1


@pytest.mark.parametrize("t", ["1e308", "-1e308", "1.7e18"])
def test_timestamps_far_from_any_clock_are_refused(folder_a, tmp_path, t):
    path = tmp_path / "x.ic3.csv"
    k = _with_cell(folder_a / "ic3.ic3.csv", path, -1, 0, t)
    with pytest.raises(ImubenchError, match="seconds") as err:
        io.read(path)
    assert err.value.line == k + 1


def test_reference_glitches_are_flagged_and_maskable(folder_a):
    import dataclasses

    from imubench.core import rotations as rot
    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    session = load_session(folder_a, only=["ic3"])
    ref = session.reference
    q = ref.q_wxyz.copy()
    flip = rot.from_rotvec(np.array([0.0, np.pi / 2, 0.0]))
    q[1000:1003] = rot.multiply(q[1000:1003], flip)  # a marker swap for three frames
    glitched = dataclasses.replace(session, reference=dataclasses.replace(ref, q_wxyz=q))
    result = evaluate(glitched, method="truth")
    found = [f for f in result.health if f.check == "glitch"]
    assert len(found) == 1 and found[0].count == 5 and found[0].spans_s[0][0] == pytest.approx(ref.t_s[999])
    masked = evaluate(glitched, method="truth", mask_unhealthy=True)
    assert masked.devices["ic3"].errors.n_samples == result.devices["ic3"].errors.n_samples - 5
    assert [f.masked for f in masked.health if f.check == "glitch"] == [True]


def test_align_none_converts_between_declared_earth_conventions():
    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    broad = Path(__file__).parents[1] / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
    session = load_session(reference=f"{broad}#optical", devices=[("imu", f"{broad}#imu")], raw=True)
    enu = evaluate(session, method="none", estimator="vqf9d", mask="movement").devices["imu"]
    assert enu.frame_conversion is None and enu.errors.total_rmse_deg < 3
    for nwu_filter in ("wb3", "madgwick"):  # NWU earth frames, 90 deg about up from BROAD's ENU
        dev = evaluate(session, method="none", estimator=nwu_filter, mask="movement").devices["imu"]
        assert dev.frame_conversion is not None and "nwu to enu (90 deg)" in dev.frame_conversion
        assert dev.errors.total_rmse_deg < 10, dev.errors
        assert dev.as_dict()["frames"]["converted"] == dev.frame_conversion


@pytest.mark.parametrize("name", sorted(__import__("imubench.estimators", fromlist=["x"]).available()))
def test_every_estimator_restarts_across_a_hole_and_marks_it(session_a, name):
    from imubench import estimators
    from imubench.core.resample import slerp

    imu = session_a.devices["wb3"]
    t = imu.t_s
    hole = (t > 20.0) & (t < 25.0)  # 5 s of CAN frames lost
    keep = np.flatnonzero(~hole)
    holed = type(imu)(t[keep], imu.gyr_rad_s[keep], imu.acc_m_s2[keep], imu.mag_uT[keep], frame=imu.frame, source="holed", clock=imu.clock)
    out = estimators.estimate(holed, name)
    assert np.array_equal(out.t_s, holed.t_s)
    assert ((out.gap_t_s > 20.0) & (out.gap_t_s < 25.0)).any()
    inside = np.linspace(20.5, 24.5, 9)
    res = slerp(out, np.concatenate([[10.0], inside]), max_interval_s=60.0)  # even a generous limit never bridges the hole
    assert res.n_in_gaps == len(inside) and res.keep.sum() == 1
    # the same estimator on the two pieces, each run on its own, gives the same attitudes: a restart
    first = estimators.estimate(holed.window(0, int(np.argmax(holed.t_s > 20.0))), name)
    np.testing.assert_allclose(out.q_wxyz[: len(first)] * np.sign(out.q_wxyz[:1, :1] * first.q_wxyz[:1, :1]), first.q_wxyz, atol=1e-12)


@pytest.mark.parametrize("method", ["fast", "physics"])
def test_a_clock_jump_is_an_error_naming_it_not_a_grid_of_the_whole_span(session_a, method):
    import dataclasses

    from imubench.pipeline.evaluation import evaluate

    imu = session_a.devices["wb3"]
    t = imu.t_s + np.where(imu.t_s > 50.0, 1e6, 0.0)  # the host clock jumps by 11 days
    jumped = dataclasses.replace(imu, t_s=t)
    session = dataclasses.replace(session_a, devices={"wb3": jumped}, truth=None)
    with pytest.raises(ImubenchError, match="jump of 1e[+]06 s") as err:
        evaluate(session, method=method, estimator="wb3")
    assert err.value.sample == int(np.argmax(t > 1e5))


def test_swapped_markers_are_a_glitch_of_the_reference(folder_a, tmp_path):
    from imubench.pipeline.evaluation import evaluate
    from imubench.pipeline.loading import load_session

    rec = tmp_path / "rec"
    rec.mkdir()
    for f in folder_a.iterdir():
        (rec / f.name).write_bytes(f.read_bytes())
    lines = (rec / "vicon.csv").read_text().splitlines()
    k = next(i for i, t in enumerate(lines) if t.startswith("Frame,")) + 2 + 1000
    for i in range(k, k + 5):  # V0 and V1 swapped by the labelling for 5 frames
        c = lines[i].split(",")
        c[2:5], c[5:8] = c[5:8], c[2:5]
        lines[i] = ",".join(c)
    (rec / "vicon.csv").write_text("\n".join(lines) + "\n")
    result = evaluate(load_session(rec, only=["ic3"]), method="fast")
    found = [f for f in result.health if f.check == "glitch"]
    assert len(found) == 1 and found[0].count == 5 and "rigid layout" in found[0].message
    assert evaluate(load_session(folder_a, only=["ic3"]), method="fast").health == ()


def test_a_gyro_in_degrees_per_second_is_refused_or_flagged():
    import dataclasses

    from imubench.core.series import AttitudeSeries, ImuSeries
    from imubench.health.checks import check_units

    rec = io.read(Path(__file__).parents[1] / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5")
    imu, opt = rec.pick(ImuSeries, "imu"), rec.pick(AttitudeSeries, "optical")
    with pytest.raises(ImubenchError, match=r"deg/s given\?"):  # fast motion: beyond any gyro's range in rad/s
        dataclasses.replace(imu, gyr_rad_s=np.degrees(imu.gyr_rad_s))
    n = int(np.argmax(np.abs(imu.gyr_rad_s).max(axis=1) > 1.5))  # slow motion: plausible numbers, wrong unit
    assert imu.t_s[n] > 20.0
    slow, ref = imu.window(0, n), opt.subset(opt.t_s < imu.t_s[n])
    found = check_units(dataclasses.replace(slow, gyr_rad_s=np.degrees(slow.gyr_rad_s)), ref, "imu (raw)")
    assert len(found) == 1 and "deg/s given as rad/s" in found[0].message
    assert check_units(slow, ref, "imu (raw)") == []


def test_a_json_result_makes_its_folder(tmp_path):
    """`--json out/sub/x.json` makes the folders it needs, as --plot does (nothing existing is touched)."""
    from conftest import REPO

    out = tmp_path / "out" / "sub" / "x.json"
    assert main(["-q", "score", "--reference", str(REPO / "examples" / "vicon.csv"), "--device", f"wb3={REPO / 'examples' / 'wb3.csv'}",
                 "--align", "none", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["devices"]["wb3"]["status"] == "ok"
