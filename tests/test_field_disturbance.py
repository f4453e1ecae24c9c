"""The field-disturbance test as a statistic: what repeats where the device returns is the room's field; what noise and
motion give does not repeat, and the gate needs both the size and the significance."""

from __future__ import annotations

import numpy as np
import pytest

from imubench.sync.physics.disturbance import FieldCheck, Revisits, room_fixed_variation
from imubench.sync.physics.settings import PhysicsSettings

SETTINGS = PhysicsSettings()
RATE_HZ = 100.0


def _path(duration_s: float = 120.0):
    """A Lissajous path (metres) with incommensurate frequencies: the device returns to each place many times, in other
    directions each time; the attitude held (the position alone makes it move)."""
    tau = np.arange(0.0, duration_s, 1.0 / RATE_HZ)
    positions = np.stack([0.4 * np.cos(2 * np.pi * 0.13 * tau), 0.4 * np.sin(2 * np.pi * 0.31 * tau), np.zeros_like(tau)], axis=1)
    r_ref_t = np.broadcast_to(np.eye(3), (len(tau), 3, 3)).copy()
    return tau, positions, r_ref_t


def _noise(n: int, seed: int, sd_deg: float) -> np.ndarray:
    """White noise smoothed over 0.2 s (as the field is) and scaled to ``sd_deg``."""
    rng = np.random.default_rng(seed)
    k = np.exp(-0.5 * (np.arange(-60, 61) / 20.0) ** 2)
    x = np.convolve(rng.normal(size=n + 120), k / k.sum(), mode="valid")[:n]
    return sd_deg * x / x.std()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_field_fixed_in_the_room_repeats_where_the_device_returns(seed):
    tau, positions, r_ref_t = _path()
    bump = 4.0 * np.exp(-np.sum((positions[:, :2] - [0.25, 0.1]) ** 2, axis=1) / (2 * 0.12**2))  # a magnet beside the path, deg
    got = room_fixed_variation(bump + _noise(len(tau), seed, 1.0), positions, tau, r_ref_t, SETTINGS)
    assert got is not None and got.revisited > 0.9
    assert got.rms_deg == pytest.approx(bump.std(), rel=0.15)  # the room-fixed part's RMS, the noise's 1 deg left out
    assert got.z > 5


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_what_noise_and_motion_give_does_not_repeat(seed):
    """A heading error of 2.5 deg in step with the velocity (a lagging magnetometer, a vibrating hand) and 1 deg of noise:
    its 95th percentile (about 3 deg, as BROAD's undisturbed trials) is what a fixed limit judged, yet nothing of it is fixed
    in the room."""
    tau, positions, r_ref_t = _path()
    vx = np.gradient(positions[:, 0], tau)
    motion = 2.5 * vx / np.abs(vx).max() + _noise(len(tau), seed, 1.0)
    assert 2.5 < np.percentile(np.abs(motion), 95) < SETTINGS.max_field_heading_deg
    got = room_fixed_variation(motion, positions, tau, r_ref_t, SETTINGS)
    assert got is not None
    assert got.rms_deg < SETTINGS.max_room_field_deg and got.z < SETTINGS.room_field_sigmas  # neither large nor significant
    assert not FieldCheck(float(np.percentile(np.abs(motion), 95)), "at revisited positions", 0.0, (), got).disturbed(SETTINGS)


def test_a_device_at_rest_has_no_revisits():
    """At rest a return repeats the magnetometer's own errors too: nothing moves, nothing is judged by revisits."""
    tau, positions, r_ref_t = _path()
    positions[:] = [0.1, 0.2, 0.3]
    assert room_fixed_variation(_noise(len(tau), 0, 1.0), positions, tau, r_ref_t, SETTINGS) is None


@pytest.mark.parametrize("rms, z, disturbed", [(1.2, 3.5, True), (1.2, 2.9, False), (0.95, 10.0, False), (3.0, 3.0, True)])
def test_the_gate_needs_the_room_fixed_part_both_large_and_significant(rms, z, disturbed):
    check = FieldCheck(1.0, "at revisited positions", 0.0, (), Revisits(rms, z, 0.9))
    assert check.disturbed(SETTINGS) is disturbed
    reasons = check.reasons(SETTINGS)
    assert bool(reasons) is disturbed
    if disturbed:
        assert f"{rms:.2f} deg RMS" in reasons[0] and f"{z:.1f} sigma" in reasons[0] and reasons[0].startswith("field_disturbed")


def test_a_heading_that_varies_grossly_is_disturbed_whatever_repeats():
    """A magnet passed in too few visits to tell from noise (the virtual lab's magnet seed 19: 1.16 deg RMS at 2.7 sigma)
    still varies the heading by 7.7 deg at the 95th percentile: disturbed, said by the 95th percentile."""
    check = FieldCheck(7.7, "at revisited positions", 0.0, (), Revisits(1.16, 2.7, 0.99))
    assert not check.repeats(SETTINGS) and check.disturbed(SETTINGS)
    assert "95th percentile" in check.reasons(SETTINGS)[0]


@pytest.mark.parametrize("p95, disturbed", [(4.5, True), (3.5, False)])
def test_without_revisits_the_95th_percentile_decides(p95, disturbed):
    """No positions, or a device that seldom returns: the heading's 95th percentile against its limit (4 deg)."""
    check = FieldCheck(p95, "over time", 0.0, (), None)
    assert check.disturbed(SETTINGS) is disturbed
    assert bool(check.reasons(SETTINGS)) is disturbed


def test_a_seldom_revisited_recording_falls_back_to_the_95th_percentile():
    """A device that returns on under ``min_revisited`` of its moving samples is judged over time and against position."""
    from imubench.sync.physics.disturbance import field_homogeneity

    tau = np.arange(0.0, 60.0, 1.0 / RATE_HZ)
    positions = np.stack([0.05 * tau, np.zeros_like(tau), np.zeros_like(tau)], axis=1)  # a straight line: never back
    r_ref_t = np.broadcast_to(np.eye(3), (len(tau), 3, 3)).copy()
    field = np.array([20.0, 0.0, -40.0])
    m_dev = np.tile(field, (len(tau), 1)) + np.random.default_rng(0).normal(scale=0.2, size=(len(tau), 3))
    check = field_homogeneity(m_dev, r_ref_t, np.eye(3), field, np.zeros(3), tau, positions, SETTINGS)
    assert check.revisits is None and check.against == "over time and against position"
    assert not check.disturbed(SETTINGS)
