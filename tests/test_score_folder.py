"""`imubench score DIR`: a recording folder's manifest, estimators for raw devices, the true alignment."""

import json

import numpy as np
import pytest
from conftest import simulated_folder

from imubench import io
from imubench.cli.main import main
from imubench.core import rotations as rot
from imubench.core.resample import slerp
from imubench.core.series import AttitudeSeries
from imubench.io.truth import read_truth
from imubench.loading import load_reference
from imubench.metrics import attitude_errors


@pytest.fixture(scope="module")
def sim_c(tmp_path_factory):
    return simulated_folder(tmp_path_factory, "C", 11)


def test_true_alignment_score_equals_an_independent_computation(sim_c, tmp_path):
    assert main(["-q", "score", str(sim_c), "--filter", "vqf9d", "--align", "truth", "--json", str(tmp_path / "s.json")]) == 0
    result = json.loads((tmp_path / "s.json").read_text())
    assert result["align"] == "truth" and set(result["devices"]) == {"wb3", "ic3"}
    truth = read_truth(sim_c)
    # the InertiaCube3 by hand: t_ref = offset + (1 + drift) t_dev, q_ref = q_world q_dev q_body
    t = truth["devices"]["ic3"]
    log = io.read(sim_c / "ic3.ic3.csv").pick(AttitudeSeries)
    aligned = AttitudeSeries(
        t["offset_s"] + (1 + t["drift_ppm"] * 1e-6) * log.t_s,
        rot.multiply(rot.multiply(t["q_world_wxyz"], log.q_wxyz), t["q_body_wxyz"]),
        parent="vicon_world",
        child="lframe",
    )
    ref = load_reference(str(sim_c / "vicon.csv")).series
    res = slerp(aligned, ref.t_s, max_interval_s=0.5)
    expected = attitude_errors(ref.q_wxyz[res.keep], res.series.q_wxyz)
    got = result["devices"]["ic3"]
    assert got["rms_deg"]["roll"] == pytest.approx(expected.rms_roll_deg, abs=1e-9)
    assert got["rms_deg"]["yaw"] == pytest.approx(expected.rms_yaw_deg, abs=1e-9)
    np.testing.assert_allclose(got["alignment"]["q_body_wxyz"], t["q_body_wxyz"], atol=1e-15)
    assert got["alignment"]["method"] == "truth" and got["alignment"]["clock"]["offset_s"] == t["offset_s"]
    # the WB-3 through VQF 9D: its ENU frame placed by the recorded magnetic north
    assert got["frames"]["parent"] == "ic3_earth_ned"
    wb3 = result["devices"]["wb3"]
    np.testing.assert_allclose(wb3["alignment"]["q_world_wxyz"], truth["earth_frames_wxyz"]["enu"], atol=1e-15)
    assert wb3["total_rmse_deg"] < 10.0 and got["total_rmse_deg"] < 10.0  # vs > 20 deg unaligned (below)


def test_unaligned_synthetic_devices_score_badly(sim_c, tmp_path):
    assert main(["-q", "score", str(sim_c), "--align", "none", "--json", str(tmp_path / "n.json")]) == 0
    result = json.loads((tmp_path / "n.json").read_text())
    assert set(result["devices"]) == {"ic3"}  # the raw WB-3 needs --filter
    assert result["devices"]["ic3"]["total_rmse_deg"] > 20.0


def test_folder_errors(sim_c, tmp_path, capsys):
    assert main(["score", str(sim_c), "--filter", "vqf6d", "--align", "truth"]) == 2
    assert "vqf_earth_6d" in capsys.readouterr().err
    assert main(["score", "--reference", str(sim_c / "vicon.csv"), "--device", f"ic3={sim_c / 'ic3.ic3.csv'}", "--align", "truth"]) == 2
    assert "needs a simulated recording folder" in capsys.readouterr().err
    assert main(["score", str(tmp_path), "--align", "none"]) == 2
    assert "no manifest.json" in capsys.readouterr().err
    assert main(["score", "--align", "none"]) == 2
    assert "needs a recording folder DIR or --reference" in capsys.readouterr().err
