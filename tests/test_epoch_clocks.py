"""Recordings on an epoch clock (bags, TUM): offsets read at the first sample, masks counted from it."""

import json

import numpy as np
import pytest
from conftest import REPO

from imubench.cli.main import main

BROAD_02 = REPO / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
EPOCH = 1_700_000_000.0


@pytest.fixture(scope="module")
def tum_pair(tmp_path_factory):
    """BROAD 02's optical attitude and its VQF 9D estimate as TUM files on an epoch clock, the device's 5 ms late."""
    from imubench.core.series import AttitudeSeries
    from imubench.estimators import estimate
    from imubench.io import tum
    from imubench.pipeline.loading import load_imu, load_reference

    d = tmp_path_factory.mktemp("epoch")
    ref = load_reference(f"{BROAD_02}#optical").series
    att = estimate(load_imu(f"{BROAD_02}#imu")[0], "vqf9d")
    tum.write(AttitudeSeries(ref.t_s + EPOCH, ref.q_wxyz, "enu", "optical"), d / "ref.tum")
    tum.write(AttitudeSeries(att.t_s + EPOCH - 0.005, att.q_wxyz, "enu", "imu"), d / "est.tum")
    return d


def test_an_epoch_clocks_offset_is_printed_at_the_first_sample(tum_pair, capsys):
    """The device's stamps are 5 ms early on the reference's epoch clock: the terminal says +5 ms at the first sample
    (not an offset in 1970 that carries fifty years of drift), and the JSON keeps both."""
    out = tum_pair / "s.json"
    assert main(["score", "--reference", str(tum_pair / "ref.tum"), "--device", f"vqf={tum_pair / 'est.tum'}", "--method", "fast",
                 "--json", str(out), "--format", "plain"]) == 0
    printed = capsys.readouterr().out
    dev = json.loads(out.read_text())["devices"]["vqf"]
    at_start = dev["clock_at_start"]
    assert at_start["t_dev_s"] == pytest.approx(EPOCH - 0.005, abs=1e-3)
    # on the dataset's own clocks the fast method finds -2.2 ms (docs/tutorial.md): here 5 ms more
    assert at_start["offset_s"] == pytest.approx(0.005 - 0.0022, abs=0.0005)
    assert dev["alignment"]["clock"]["offset_s"] == pytest.approx(at_start["offset_s"] - dev["alignment"]["clock"]["drift_ppm"] * 1e-6 * at_start["t_dev_s"])
    assert f"{at_start['offset_s'] * 1e3:+.2f} ms at the device's first sample" in printed


def test_a_mask_from_the_first_sample_works_on_an_epoch_clock(tum_pair):
    """--mask +10:+60 selects fifty seconds counted from the first reference sample; the JSON names it so."""
    out = tum_pair / "m.json"
    assert main(["-q", "score", "--reference", str(tum_pair / "ref.tum"), "--device", f"vqf={tum_pair / 'est.tum'}",
                 "--align", "none", "--mask", "+10:+60", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["mask"] == "+10:+60"
    n = doc["devices"]["vqf"]["n_samples"]
    assert n == pytest.approx(50 * 285.714, rel=0.02)
    assert main(["-q", "score", "--reference", str(tum_pair / "ref.tum"), "--device", f"vqf={tum_pair / 'est.tum'}",
                 "--align", "none", "--mask", "+60:+10"]) == 2
