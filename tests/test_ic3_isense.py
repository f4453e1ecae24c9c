"""The InertiaCube3 ctypes binding against a stand-in isense library built here from C (tests/isense_standin.c)."""

import ctypes
import json
import math
import shutil
import subprocess
import time

import numpy as np
import pytest
from conftest import REPO

from imubench import io
from imubench.cli.main import main
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries
from imubench.hwdrivers.ic3 import isense
from imubench.hwdrivers.ic3.recorder import record_ic3

SOURCE = REPO / "tests" / "isense_standin.c"


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    """The stand-in library in both structure layouts (gcc is required: the ctypes path must run in CI)."""
    gcc = shutil.which("gcc") or shutil.which("cc")
    assert gcc, "a C compiler (gcc) is needed to build the stand-in isense library"
    out = tmp_path_factory.mktemp("isense")
    built = {}
    for layout, version in (("4", "4.237f"), ("3", "3.58f")):
        lib = out / f"libisense_v{layout}.so"
        subprocess.run([gcc, "-shared", "-fPIC", "-O1", "-Wall", "-Werror", f"-DSTANDIN_LAYOUT={layout}",
                        f"-DSTANDIN_VERSION={version}", str(SOURCE), "-o", str(lib), "-lm"], check=True)
        built[layout] = lib
    return built


def motion(t):
    return 40 * np.sin(2 * np.pi * 0.2 * t), 20 * np.sin(2 * np.pi * 0.3 * t), 10 * np.sin(2 * np.pi * 0.5 * t)


@pytest.mark.parametrize("layout", ["4", "3"])
def test_ctypes_structures_match_the_c_compilers_layout(libs, layout):
    fn = ctypes.CDLL(str(libs[layout])).standin_offsets
    fn.restype = ctypes.c_char_p
    c = dict(item.split("=") for item in fn().decode().strip(";").split(";"))
    lay = isense.LAYOUTS[layout]
    structs = {"TrackerInfo": isense.TrackerInfo, "StationInfo": lay.station_info, "StationData": lay.station_data,
               "TrackingData": lay.tracking_data}
    for name, cls in structs.items():
        assert ctypes.sizeof(cls) == int(c[name]), name
    checked = 0
    for key, offset in c.items():
        if "." in key:
            struct, field = key.split(".")
            assert getattr(structs[struct], field).offset == int(offset), key
            checked += 1
    assert checked >= 21
    assert ctypes.sizeof(lay.station_data) == 444  # the same size in both generations: why the version must be checked


def test_version_decides_the_layout_and_unknown_versions_are_refused():
    assert isense.layout_for_version(4.237).name == "4" and isense.layout_for_version(3.58).name == "3"
    for v in (4.1, 5.0, 2.9, 0.0):
        with pytest.raises(ImubenchError, match="structure layout is not known"):
            isense.layout_for_version(v)


@pytest.mark.parametrize("layout", ["4", "3"])
def test_tracker_reads_every_sample_through_the_ring_buffer(libs, layout):
    lib = isense.IsenseLibrary(libs[layout])
    with lib.open(0) as tracker:
        assert tracker.layout.name == layout and tracker.model == 11  # ISD_ICUBE3
        time.sleep(0.3)
        first = tracker.read()
        time.sleep(0.2)
        second = tracker.read()
    samples = first + second
    t = np.array([s.device_time_s for s in samples])
    assert len(samples) >= 60
    np.testing.assert_allclose(np.diff(t), 1 / 180, atol=2e-6)  # nothing lost between or inside reads
    ypr = np.array([s.euler_deg for s in samples])
    np.testing.assert_allclose(ypr, np.column_stack(motion(t)), atol=2e-4)
    q = np.array([s.q_wxyz for s in samples], dtype=float)
    assert np.degrees(rot.angle_between(q, rot.from_euler_zyx(ypr, degrees=True))).max() < 1e-3
    acc = np.array([s.acc_m_s2 for s in samples])
    np.testing.assert_allclose(np.linalg.norm(acc, axis=1), 9.80665, atol=1e-4)
    if layout == "4":
        np.testing.assert_allclose(np.linalg.norm([s.mag_uT for s in samples], axis=1), 100 * math.hypot(0.2, 0.4), atol=1e-3)
    else:
        assert samples[0].mag_uT is None


def test_wrong_version_and_missing_tracker_are_clear_errors(libs, monkeypatch):
    lib = isense.IsenseLibrary(libs["4"])
    with pytest.raises(ImubenchError, match="no InterSense tracker answered on port 99"):
        lib.open(99)
    monkeypatch.setenv("ISENSE_STANDIN_VERSION", "5.02")
    with pytest.raises(ImubenchError, match="isense library version 5.02: its structure layout is not known"):
        lib.open(0)
    monkeypatch.delenv("ISENSE_STANDIN_VERSION")
    with lib.open(0):  # closed after the failure: the tracker can be opened again
        pass
    with pytest.raises(ImubenchError, match="cannot load the isense library"):
        isense.IsenseLibrary("/nonexistent/libisense.so")


def test_recorder_writes_an_ic3_log_with_losses_and_silence_counted(libs, monkeypatch, tmp_path):
    monkeypatch.setenv("ISENSE_STANDIN_LOST_EVERY", "10")
    monkeypatch.setenv("ISENSE_STANDIN_SILENT_AFTER_S", "0.4")
    monkeypatch.setenv("ISENSE_STANDIN_SILENT_FOR_S", "0.7")
    events = []
    s = record_ic3(libs["4"], tmp_path / "ic3.ic3.csv", duration_s=1.6, silence_timeout_s=0.3, on_event=events.append)
    att = io.read(tmp_path / "ic3.ic3.csv").pick(AttitudeSeries)
    c = s.counts
    assert c.written == len(att) and c.tracking_lost >= 0.09 * c.samples and c.written + c.tracking_lost == c.samples
    assert [e.kind for e in events] == ["silent", "answering"]
    assert len(c.gaps) == 1 and c.gaps[0][1] - c.gaps[0][0] == pytest.approx(0.7, abs=0.02)
    dt = np.diff(att.t_s)
    assert (dt > 0).all() and np.median(dt) == pytest.approx(1 / 180, abs=1e-4)
    # each row is one of the tracker's samples, at its own time on the host clock (to within a sample)
    ypr = rot.to_euler_zyx(att.q_wxyz, degrees=True)
    k0 = int(np.argmin([np.abs(np.column_stack(motion(np.array([k / 180])))[0] - ypr[0]).sum() for k in range(40)]))
    k = k0 + np.rint((att.t_s - att.t_s[0]) * 180).astype(int)
    np.testing.assert_allclose(ypr, np.column_stack(motion(k / 180)), atol=1e-3)
    assert not np.isin(k % 10, [9]).any()  # the tracking-lost samples are not in the log
    doc = json.loads((tmp_path / "ic3.record.json").read_text())
    assert doc["struct_layout"] == "4" and doc["counts"]["written"] == c.written


def test_record_ic3_cli(libs, tmp_path, capsys):
    out = tmp_path / "x.ic3.csv"
    assert main(["record", "ic3", "--library", str(libs["3"]), "--out", str(out), "--duration", "0.5"]) == 0
    assert "isense 3.58, layout 3" in capsys.readouterr().out
    assert len(io.read(out).pick(AttitudeSeries)) > 50
    assert main(["-q", "record", "ic3", "--library", str(libs["3"]), "--out", str(out), "--duration", "0.1"]) == 2


@pytest.mark.hardware
def test_a_real_inertiacube3(tmp_path):
    import os

    library = os.environ.get("IMUBENCH_ISENSE_LIBRARY")
    if not library:
        pytest.skip("set IMUBENCH_ISENSE_LIBRARY to InterSense's isense library")
    s = record_ic3(library, tmp_path / "ic3.ic3.csv", duration_s=5.0)
    assert s.counts.written > 5 * 100 and not s.counts.gaps
