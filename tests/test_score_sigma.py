"""An absolute alignment's stated uncertainty carried through the score (imubench.pipeline.score_sigma), the gate that follows,
and the rig checked against what a recording identifies itself."""

import math

import numpy as np
import pytest
from conftest import simulated_folder

from imubench.core import rotations as rot
from imubench.pipeline import evaluation as ev
from imubench.pipeline.loading import load_session
from imubench.pipeline.score import DeviceScore, ScoredSamples
from imubench.pipeline.score_sigma import gate, score_sigma
from imubench.sync.alignment import Alignment


def _samples(error_rotvec=(0.0, 0.0, 0.0), rate=(0.0, 0.0, 0.0), n=2001, rate_hz=100.0):
    """A reference turning at a constant body ``rate`` (rad/s) and a device ``error_rotvec`` off it in the world frame."""
    t = np.arange(n) / rate_hz
    q_ref = rot.from_rotvec(np.outer(t, rate)) if np.any(rate) else np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    q_dev = rot.multiply(rot.from_rotvec(np.asarray(error_rotvec, dtype=float)), q_ref)
    return ScoredSamples(t, q_ref, q_dev)


def _alignment(**uncertainty):
    return Alignment([1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, "physics", uncertainty=uncertainty)


def test_north_moves_a_heading_error_by_its_1_sigma():
    """A device 1.5 deg off about the vertical: north's 1-sigma of 0.4 deg moves its total by 0.4 deg (1.9 or 1.1)."""
    sigma = score_sigma(_samples((0.0, 0.0, math.radians(1.5))), _alignment(world_deg=0.4))
    assert sigma.parts_deg["world_deg"] == pytest.approx(0.4, abs=1e-9)
    assert sigma.total_deg == pytest.approx(0.4, abs=1e-9) and sigma.largest() == "world_deg"


def test_q_body_and_the_tilt_move_an_exact_device_by_their_1_sigma_and_shares_add_in_quadrature():
    """A device without error: q_body's 1-sigma (a 3-D angle) moves the total by itself (a third of its square about each
    axis), the tilt's by itself about each horizontal axis (their root sum of squares); the total is the shares' root sum
    of squares."""
    sigma = score_sigma(_samples(), _alignment(body_deg=0.3, tilt_deg=0.2))
    assert sigma.parts_deg["body_deg"] == pytest.approx(0.3, abs=1e-9)
    assert sigma.parts_deg["tilt_deg"] == pytest.approx(0.2 * math.sqrt(2.0), abs=1e-9)
    assert sigma.total_deg == pytest.approx(math.hypot(0.3, 0.2 * math.sqrt(2.0)), abs=1e-9)


def test_the_clock_moves_a_turning_device_by_its_rate_times_the_offset():
    """A device turning at 2 rad/s: a 1 ms offset 1-sigma moves it 2 mrad (0.115 deg); a drift's 1-sigma by its rate times
    the drift over half the recording at most, less in the middle (about the samples' middle: RMS over a ramp, 1/sqrt 3)."""
    samples = _samples(rate=(0.0, 0.0, 2.0))
    sigma = score_sigma(samples, _alignment(offset_s=0.001, drift_ppm=50.0))
    assert sigma.parts_deg["offset_s"] == pytest.approx(math.degrees(2.0 * 0.001), rel=1e-3)
    half = 0.5 * (samples.t_s[-1] - samples.t_s[0])
    assert sigma.parts_deg["drift_ppm"] == pytest.approx(math.degrees(2.0 * 50e-6 * half) / math.sqrt(3.0), rel=0.01)


def test_the_gate_fails_a_score_the_recording_leaves_too_uncertain_naming_the_quantity():
    samples = _samples((0.0, 0.0, math.radians(1.0)))
    device = DeviceScore("dev", "w", "b", None, 0, 0, alignment=_alignment(world_deg=0.8, body_deg=0.05), samples=samples)
    failed = gate(device, 0.5)
    # a q_body turn across a 1 deg heading error moves it by less than the turn: north's share, and at most both
    assert failed.status == "failed" and 0.8 - 1e-9 <= failed.score_sigma.total_deg <= math.hypot(0.8, 0.05)
    reason = failed.alignment.failure[0]
    assert reason.startswith("alignment_uncertain") and "north (q_world's heading), 1-sigma 0.80 deg" in reason and "at most 0.5" in reason
    assert failed.alignment.failure[-1].startswith("fix") and "imubench calibrate" in failed.alignment.failure[-1]  # the rig workflow
    passed = gate(device, 1.0)
    assert passed.status == "ok" and passed.score_sigma.total_deg == failed.score_sigma.total_deg
    assert gate(DeviceScore("dev", "w", "b", None, 0, 0, alignment=_alignment(), samples=samples), 0.1).status == "ok"  # nothing stated


def test_the_gate_names_the_largest_share_whatever_its_name_and_states_a_clock_in_milliseconds():
    """A device turning at 2 rad/s with a 10 ms offset 1-sigma (1.15 deg of total) and a 0.3 deg north: the offset is the
    largest share, though its name is not the last; its 1-sigma is said in ms, q_body's in its own degrees."""
    samples = _samples((0.0, 0.0, math.radians(1.0)), rate=(0.0, 0.0, 2.0))
    device = DeviceScore("dev", "w", "b", None, 0, 0, alignment=_alignment(offset_s=0.01, world_deg=0.3), samples=samples)
    failed = gate(device, 0.5)
    assert failed.score_sigma.largest() == "offset_s" and sorted(failed.score_sigma.parts_deg)[-1] == "world_deg"
    assert "most through the clock offset, 1-sigma 10.00 ms" in failed.alignment.failure[0]
    body = gate(DeviceScore("dev", "w", "b", None, 0, 0, alignment=_alignment(body_deg=0.8), samples=_samples()), 0.5)
    assert "most through q_body, 1-sigma 0.80 deg" in body.alignment.failure[0]
    assert body.score_sigma.as_dict() == {"total_deg": body.score_sigma.total_deg, "parts_deg": {"body_deg": body.score_sigma.total_deg},
                                          "sigmas": {"body_deg": 0.8}}


@pytest.fixture(scope="module")
def rig_and_trials(tmp_path_factory):
    """A rig from trial B of seed 4, and two recordings of the same rig (B again) and of the same rig in another
    room whose Vicon world is 2.5 deg off level (the rig's vertical is not this room's)."""
    rig = ev.calibrate(load_session(simulated_folder(tmp_path_factory, "B", 4), raw=True, only=["wb3"]))
    same = load_session(simulated_folder(tmp_path_factory, "B", 4), raw=True, only=["wb3"])
    moved = load_session(simulated_folder(tmp_path_factory, "tilted", 4, "vicon.tilt_deg=[2.5, 0.0]"), raw=True, only=["wb3"])
    return rig, same, moved


def test_a_rig_from_another_room_disagrees_with_the_recording_and_fails_where_it_moves_the_score(rig_and_trials):
    rig, same, moved = rig_and_trials
    ok = ev.evaluate(same, method="rig", estimator="wb3", options=ev.AlignOptions(rig=rig)).devices["wb3"]
    assert ok.status == "ok" and not any(f.startswith("rig_disagrees") for f in ok.alignment.flags)
    checked = {c["quantity"]: c for c in ok.alignment.diagnostics["rig_check"]["checked"]}
    assert {"vertical", "north", "q_body"} <= set(checked) and all(c["angle_deg"] <= c["allowed_deg"] for c in checked.values())
    bad = ev.evaluate(moved, method="rig", estimator="wb3", options=ev.AlignOptions(rig=rig)).devices["wb3"]
    vertical = {c["quantity"]: c for c in bad.alignment.diagnostics["rig_check"]["checked"]}["vertical"]
    assert vertical["angle_deg"] == pytest.approx(2.5, abs=0.05) and vertical["angle_deg"] > vertical["allowed_deg"]
    assert any(f.startswith("rig_disagrees") and "vertical" in f for f in bad.alignment.flags)
    assert bad.status == "failed" and bad.alignment.failure[0].startswith("rig_disagrees")
    assert abs(bad.errors.total_rmse_deg - bad.true_errors.total_rmse_deg) > 0.5  # the rig's score was wrong: failing it was right
    physics = ev.evaluate(moved, method="physics", estimator="wb3").devices["wb3"]  # the recording's own physics measures the room
    assert physics.status == "ok" and abs(physics.errors.total_rmse_deg - physics.true_errors.total_rmse_deg) < 0.05


def test_a_rig_that_disagrees_within_the_tolerance_states_the_disagreement_in_its_1_sigma(tmp_path_factory, rig_and_trials):
    """The rig of the level room scoring a room 1.4 deg off level (the virtual lab's ``tilted``, seed 4): the vertical
    disagrees, the score moves under the 0.5 deg tolerance, so it passes, flagged; its 1-sigma carries the move
    (``rig_disagrees``), which covers how far the score is from the truth's (it stated 0.01 deg for a 0.25 deg error)."""
    rig, _, _ = rig_and_trials
    tilted = load_session(simulated_folder(tmp_path_factory, "tilted", 4), raw=True, only=["wb3"])
    dev = ev.evaluate(tilted, method="rig", estimator="wb3", options=ev.AlignOptions(rig=rig)).devices["wb3"]
    assert any(f.startswith("rig_disagrees") for f in dev.alignment.flags)
    share = dev.score_sigma.parts_deg["rig_disagrees"]
    assert dev.score_sigma.total_deg >= share > 0.1
    assert abs(dev.errors.total_rmse_deg - dev.true_errors.total_rmse_deg) <= 2 * dev.score_sigma.total_deg
    assert dev.status == ("ok" if share <= 0.5 else "failed")
