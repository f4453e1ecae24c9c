"""`imubench score DIR`: a recording folder's manifest, estimators for raw devices, the true alignment."""

import json

import numpy as np
import pytest
from conftest import simulated_folder
from scipy.spatial.transform import Rotation as R
from scipy.spatial.transform import Slerp

from imubench import estimators, io
from imubench.cli.main import main
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.io.truth import read_truth
from imubench.pipeline.loading import load_reference


@pytest.fixture(scope="module")
def sim_c(tmp_path_factory):
    return simulated_folder(tmp_path_factory, "C", 11)


def _scored_by_hand(ref, t_dev, q_dev, q_world, q_body, offset_s, drift_ppm):
    """A device scored with scipy alone: t_ref = offset + (1 + drift) t_dev, q_ref = q_world q_dev q_body, SLERP onto the
    reference's stamps (scipy's Slerp, not across intervals over 0.5 s), the paper's Euler RMS and BROAD's angles
    from their formulas (the earth-frame error q_dev q_ref*)."""
    t_ref_dev = offset_s + (1 + drift_ppm * 1e-6) * t_dev
    aligned = R.from_quat(q_world, scalar_first=True) * R.from_quat(q_dev, scalar_first=True) * R.from_quat(q_body, scalar_first=True)
    dt = np.diff(t_ref_dev)
    inside = (ref.t_s >= t_ref_dev[0]) & (ref.t_s <= t_ref_dev[-1])
    inside &= dt[np.clip(np.searchsorted(t_ref_dev, ref.t_s, side="right") - 1, 0, len(dt) - 1)] <= 0.5
    dev_at_ref = Slerp(t_ref_dev, aligned)(ref.t_s[inside])
    ref_r = R.from_quat(ref.q_wxyz[inside], scalar_first=True)
    ypr = (dev_at_ref.as_euler("ZYX", degrees=True) - ref_r.as_euler("ZYX", degrees=True) + 180.0) % 360.0 - 180.0
    err = (dev_at_ref * ref_r.inv()).as_quat(scalar_first=True)
    w, z = np.abs(err[:, 0]), np.abs(err[:, 3])
    rms = lambda x: float(np.sqrt(np.mean(x**2)))  # noqa: E731
    return {"n_samples": int(inside.sum()), "roll": rms(ypr[:, 2]), "pitch": rms(ypr[:, 1]), "yaw": rms(ypr[:, 0]),
            "total_rmse_deg": rms(np.degrees(2 * np.arccos(np.clip(w, 0, 1)))),
            "heading_rmse_deg": rms(np.degrees(2 * np.arctan(z / w))),
            "inclination_rmse_deg": rms(np.degrees(2 * np.arccos(np.clip(np.hypot(w, z), 0, 1))))}


def test_true_alignment_score_equals_an_independent_computation(sim_c, tmp_path):
    assert main(["-q", "score", str(sim_c), "--filter", "vqf9d", "--align", "truth", "--json", str(tmp_path / "s.json")]) == 0
    result = json.loads((tmp_path / "s.json").read_text())
    assert result["align"] == "truth" and set(result["devices"]) == {"wb3", "ic3"}
    truth = read_truth(sim_c)
    ref = load_reference(str(sim_c / "vicon.csv")).series  # the markers' fit is tested against scipy's align_vectors
    ic3, wb3 = truth["devices"]["ic3"], truth["devices"]["wb3"]
    log = io.read(sim_c / "ic3.ic3.csv").pick(AttitudeSeries)
    vqf = estimators.estimate(io.read(sim_c / "wb3.can.csv").pick(ImuSeries), "vqf9d")  # VQF is tested against its frames
    expected = {
        "ic3": _scored_by_hand(ref, log.t_s, log.q_wxyz, ic3["q_world_wxyz"], ic3["q_body_wxyz"], ic3["offset_s"], ic3["drift_ppm"]),
        # the WB-3 through VQF 9D: its ENU frame placed by the recorded magnetic north
        "wb3": _scored_by_hand(ref, vqf.t_s, vqf.q_wxyz, truth["earth_frames_wxyz"]["enu"], wb3["q_body_wxyz"], wb3["offset_s"],
                               wb3["drift_ppm"]),
    }
    for name, want in expected.items():
        got = result["devices"][name]
        assert got["status"] == "ok" and got["n_samples"] == want["n_samples"]
        for axis in ("roll", "pitch", "yaw"):
            assert got["rms_deg"][axis] == pytest.approx(want[axis], abs=1e-7)
        for key in ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"):
            assert got[key] == pytest.approx(want[key], abs=1e-5)  # (acos near 0 keeps half the digits; the project uses atan2)
    got = result["devices"]["ic3"]
    np.testing.assert_allclose(got["alignment"]["q_body_wxyz"], ic3["q_body_wxyz"], atol=1e-15)
    assert got["alignment"]["method"] == "truth" and got["alignment"]["clock"]["offset_s"] == ic3["offset_s"]
    assert got["frames"]["parent"] == "ic3_earth_ned"
    np.testing.assert_allclose(result["devices"]["wb3"]["alignment"]["q_world_wxyz"], truth["earth_frames_wxyz"]["enu"], atol=1e-15)


def test_unaligned_synthetic_devices_score_badly_and_fail_the_claim(sim_c, tmp_path):
    """The virtual lab's devices are not aligned with its Vicon: --align none's claim fails (exit 3), the errors kept as
    unreliable, far from what the best rotations leave."""
    assert main(["-q", "score", str(sim_c), "--align", "none", "--json", str(tmp_path / "n.json")]) == 3
    result = json.loads((tmp_path / "n.json").read_text())
    assert set(result["devices"]) == {"ic3"}  # the raw WB-3 needs --filter
    dev = result["devices"]["ic3"]
    assert dev["status"] == "failed" and dev["unreliable"]["total_rmse_deg"] > 20.0
    assert dev["alignment"]["failure"][0].startswith("claim_wrong")


def test_folder_errors(sim_c, tmp_path, capsys):
    assert main(["score", str(sim_c), "--filter", "vqf6d", "--align", "truth"]) == 2
    assert "vqf_earth_6d" in capsys.readouterr().err
    assert main(["score", "--reference", str(sim_c / "vicon.csv"), "--device", f"ic3={sim_c / 'ic3.ic3.csv'}", "--align", "truth"]) == 2
    assert "needs a simulated recording folder" in capsys.readouterr().err
    assert main(["score", str(tmp_path), "--align", "none"]) == 2
    assert "no manifest.json" in capsys.readouterr().err
    assert main(["score", "--align", "none"]) == 2
    assert "(a recording folder DIR, or --reference FILE)" in capsys.readouterr().err  # the library's words, the CLI's flag
