"""`imubench simulate`: recording folders that the Foundation readers load, reproducibly."""

import filecmp
import json

import numpy as np
import pytest

from imubench import io
from imubench.cli.main import main
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries
from imubench.io.manifest import read_manifest
from imubench.io.truth import read_truth, read_truth_arrays
from imubench.pipeline.loading import load_device, load_imu, load_reference
from imubench.sim import load_trial, parse_overrides, simulate, write_folder
from imubench.sim.devices import sample
from imubench.sim.simulate import FILES


@pytest.mark.parametrize("trial", ["A", "B", "C", "D"])
def test_simulate_writes_a_folder_the_readers_load(tmp_path, trial, capsys):
    out = tmp_path / trial
    assert main(["simulate", trial, "--out", str(out), "--seed", "3"]) == 0
    assert f"wrote trial {trial}" in capsys.readouterr().out
    manifest = read_manifest(out)
    assert set(manifest.devices) == {"wb3", "ic3"} and manifest.truth == out / "truth.json"
    ref = load_reference(manifest.reference)
    markers = io.read(manifest.reference).pick(MarkerSeries)
    rate = load_trial(trial).config["vicon"]["rate_hz"]
    assert len(markers) == int(load_trial(trial).duration_s * rate) + 1 and markers.names == ("V0", "V1", "V2", "V3")
    wb3_spec, wb3_kind = manifest.devices["wb3"]
    imu, _ = load_imu(wb3_spec)
    assert wb3_kind == "raw-imu" and isinstance(imu, ImuSeries) and imu.mag_uT is not None
    ic3_spec, ic3_kind = manifest.devices["ic3"]
    ic3 = load_device(ic3_spec).series
    assert ic3_kind == "attitude" and isinstance(ic3, AttitudeSeries) and ic3.parent == "ic3_earth_ned"
    truth = read_truth(out)
    assert truth["trial"] == trial and truth["seed"] == 3 and set(truth["devices"]) == {"wb3", "ic3"}
    for dev in truth["devices"].values():
        assert abs(np.linalg.norm(dev["q_world_wxyz"]) - 1) < 1e-12 and abs(np.linalg.norm(dev["q_body_wxyz"]) - 1) < 1e-12
        assert abs(dev["clock"]["offset_s"]) <= 2.0 and abs(dev["clock"]["drift_ppm"]) <= 100.0
    arrays = read_truth_arrays(out)
    assert arrays["t_s"][1] - arrays["t_s"][0] == pytest.approx(1e-3) and arrays["sites/wb3/acc_m_s2"].shape == (len(arrays["t_s"]), 3)
    # the reference attitude from the markers is the truth, to within the 0.1 mm marker noise
    q_true = sample(arrays["t_s"], arrays["q_world_lframe_wxyz"], ref.series.t_s)
    assert np.degrees(rot.angle_between(q_true, ref.series.q_wxyz)).max() < 0.2


def test_noiseless_markers_give_the_body_truth(tmp_path):
    sim = simulate(load_trial("C", parse_overrides(["vicon.noise_m=0.0"])), 1)
    write_folder(sim, tmp_path / "c")
    for method in ("fit", "three"):
        ref = load_reference(str(tmp_path / "c" / FILES["vicon"]), marker_method=method).series
        q_true = sample(sim.truth.t_s, sim.truth.q_world_lframe, ref.t_s)
        assert np.degrees(rot.angle_between(q_true, ref.q_wxyz)).max() < 0.01


def test_occlusions_become_gaps_in_the_reference(tmp_path):
    sim = simulate(load_trial("B", parse_overrides(["vicon.occlusion_rate_hz=0.3", "vicon.occlusion_mean_s=0.5"])), 2)
    write_folder(sim, tmp_path / "b")
    markers = io.read(tmp_path / "b" / FILES["vicon"]).pick(MarkerSeries)
    hidden = np.isnan(markers.positions_m).any(axis=2)
    assert 0.02 < hidden.mean() < 0.5
    np.testing.assert_array_equal(hidden, np.isnan(sim.vicon.positions_m).any(axis=2))
    ref = load_reference(str(tmp_path / "b" / FILES["vicon"]), marker_method="three").series
    assert len(ref.gap_t_s) > 0  # frames without the three markers are gaps, not made-up attitudes


def test_the_same_seed_gives_the_same_bytes_and_another_seed_does_not(tmp_path):
    for name, seed in (("one", 5), ("two", 5), ("other", 6)):
        assert main(["-q", "simulate", "C", "--out", str(tmp_path / name), "--seed", str(seed)]) == 0
    files = sorted(p.name for p in (tmp_path / "one").iterdir())
    assert files == sorted([*(v for k, v in FILES.items() if k != "wb3_imu"), "manifest.json"])
    match, mismatch, errors = filecmp.cmpfiles(tmp_path / "one", tmp_path / "two", files, shallow=False)
    assert match == files and not mismatch and not errors
    _, differ, _ = filecmp.cmpfiles(tmp_path / "one", tmp_path / "other", files, shallow=False)
    assert set(differ) >= {FILES["vicon"], FILES["wb3"], FILES["ic3"], FILES["truth"], FILES["arrays"]}


def test_setting_one_part_leaves_the_others_random_draws_alone():
    base = simulate(load_trial("C"), 4)
    pinned = simulate(load_trial("C", parse_overrides(["wb3.mounting=[1.0, 0.0, 0.0, 0.0]"])), 4)
    np.testing.assert_array_equal(base.devices["ic3"].q_body, pinned.devices["ic3"].q_body)
    assert base.devices["wb3"].clock == pinned.devices["wb3"].clock
    np.testing.assert_array_equal(base.ic3.q_wxyz, pinned.ic3.q_wxyz)
    np.testing.assert_array_equal(pinned.devices["wb3"].q_body, [1.0, 0.0, 0.0, 0.0])


def test_simulate_refuses_to_overwrite_and_reports_bad_settings(tmp_path, capsys):
    out = tmp_path / "a"
    out.mkdir()
    (out / "mine.txt").write_text("a user's notes")
    assert main(["simulate", "D", "--out", str(out)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert (out / "mine.txt").read_text() == "a user's notes" and not (out / "vicon.csv").exists()
    assert main(["simulate", "D", "--out", str(tmp_path / "b"), "--set", "ic3.poll_period=0.01"]) == 2
    assert "unknown key 'ic3.poll_period'" in capsys.readouterr().err
    assert main(["simulate", "D", "--out", str(tmp_path / "b"), "--set", "ic3.stall_probability=0.99"]) == 2
    assert "late_probability + stall_probability" in capsys.readouterr().err
    assert main(["simulate", "--list"]) == 0
    assert "pitch90" in capsys.readouterr().out


def test_truth_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "truth.json"
    bad.write_text(json.dumps({"schema": "something else"}))
    with pytest.raises(ImubenchError, match=r"truth\.json.*schema 'imubench-truth'"):
        read_truth(tmp_path)
    with pytest.raises(ImubenchError, match="no manifest.json"):
        read_manifest(tmp_path)


def _arrays_of(sim):
    from imubench.sim.simulate import _truth_arrays

    out = {f"truth/{k}": v for k, v in _truth_arrays(sim.truth).items()}
    out.update(vicon=sim.vicon.positions_m, wb3_t=sim.wb3.t_s, wb3_gyr=sim.wb3.gyr_rad_s, wb3_acc=sim.wb3.acc_m_s2,
               wb3_mag=sim.wb3.mag_uT, ic3_t=sim.ic3.t_s, ic3_q=sim.ic3.q_wxyz)
    return out


@pytest.mark.parametrize(("trial", "stretches"), [("A", (333, 4096)), ("B", (3, 1000))])
def test_stretches_of_any_length_give_the_simulation_of_the_whole(trial, stretches):
    """The truth is played and recorded a stretch at a time (the lowpasses' state, the samplers and the
    motion carried across): any stretch length gives the same bits as one stretch of the whole trial."""
    sets = ["vicon.occlusion_rate_hz=0.5"] + (["duration_s=9.0"] if trial == "B" else [])  # (stretches of 3 samples: 3000 of them)
    short = load_trial(trial, parse_overrides(sets))
    whole = _arrays_of(simulate(short, 7, stretch=10**9))
    for stretch in stretches:
        parts = _arrays_of(simulate(short, 7, stretch=stretch))
        for name, values in whole.items():
            np.testing.assert_array_equal(parts[name], values, err_msg=f"{name}, stretches of {stretch}")


def test_write_trial_writes_the_folder_write_folder_writes(tmp_path):
    from imubench.sim import write_trial

    trial = load_trial("B", parse_overrides(["duration_s=15.0"]))
    write_folder(simulate(trial, 2), tmp_path / "held")
    write_trial(trial, 2, tmp_path / "streamed", stretch=1000)
    files = sorted(p.name for p in (tmp_path / "held").iterdir())
    match, mismatch, errors = filecmp.cmpfiles(tmp_path / "held", tmp_path / "streamed", files, shallow=False)
    assert match == files and not mismatch and not errors
    with pytest.raises(ImubenchError, match="refusing to overwrite"):
        write_trial(trial, 2, tmp_path / "streamed")


def test_the_compiled_playback_equals_the_bindings_loop():
    from imubench.sim.motion import JointMotion
    from imubench.sim.playback import Player

    trial = load_trial("B")
    motion = JointMotion(dict(trial.profiles), initial_rad=trial.initial_rad, active_s=trial.active_s, rng=np.random.default_rng(3))
    t = np.arange(5000, 9001) / 1000.0
    q = motion(t)
    compiled = Player(threads=2)(t, *q)
    python = Player(compiled=False)(t, *q)
    assert Player(threads=2).loop is not None  # the library was found: the compiled loop was the one tested
    np.testing.assert_array_equal(compiled.q_world_lframe, python.q_world_lframe)
    for name, site in python.sites.items():
        for field in ("gyr_rad_s", "acc_m_s2", "mag_uT", "q_world_site", "pos_m"):
            np.testing.assert_array_equal(getattr(compiled.sites[name], field), getattr(site, field), err_msg=f"{name}.{field}")
    for name, pos in python.markers_m.items():
        np.testing.assert_array_equal(compiled.markers_m[name], pos)
    assert np.ptp(python.sites["wb3"].gyr_rad_s) > 1.0  # it moved


def test_the_truth_writer_refuses_a_truth_that_ends_early(tmp_path):
    from imubench.io.truth import truth_arrays_writer

    with pytest.raises(ImubenchError, match="ended early"):
        with truth_arrays_writer(tmp_path / "truth.h5", 10) as write:
            write(0, {"t_s": np.arange(6.0)})
    assert not (tmp_path / "truth.h5").exists()


def test_a_long_trials_vicon_csv_written_by_a_second_process_is_the_same_and_its_errors_arrive(tmp_path, monkeypatch):
    import sys

    import imubench.sim.simulate  # noqa: F401 - the module, not the function the package exports
    from imubench.io import parallel
    from imubench.sim import write_trial

    module = sys.modules["imubench.sim.simulate"]
    trial = load_trial("B", parse_overrides(["duration_s=10.0"]))
    write_trial(trial, 4, tmp_path / "here")
    monkeypatch.setattr(parallel, "PARALLEL_ROWS", 0)
    monkeypatch.setattr(parallel, "can_fork", lambda: True)  # whatever threads other tests left running
    write_trial(trial, 4, tmp_path / "forked")
    files = sorted(p.name for p in (tmp_path / "here").iterdir())
    match, mismatch, errors = filecmp.cmpfiles(tmp_path / "here", tmp_path / "forked", files, shallow=False)
    assert match == files and not mismatch and not errors

    def broken(*args, **kwargs):
        raise ImubenchError("the disk is full", source=args[1])

    monkeypatch.setattr(module.vicon_csv, "write", broken)
    with pytest.raises(ImubenchError, match="the disk is full"):
        write_trial(trial, 4, tmp_path / "failed")
    assert not (tmp_path / "failed").exists()
