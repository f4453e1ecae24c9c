"""The WB-3 CAN protocol: DBC, counts, quaternion packing, bus load, and the decoder on bad input."""

import math
import tomllib

import numpy as np
import pytest
from conftest import REPO, documented, random_quats

from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.io import wb3_frames
from imubench.io import wb3_protocol as p


def random_counts(rng, n):
    return {k: rng.integers(0, 4096, (n, 3)) for k in p.TRIADS}


def frames_of(counts, quat=None, first_counter=0, t0=1000.0):
    """(t, id, data) of every frame, samples 5 ms apart."""
    out = []
    for k, frames in enumerate(wb3_frames.encode_samples(counts, quat, first_counter=first_counter)):
        out += [(t0 + k * 0.005 + j * 1e-4, i, d) for j, (i, d) in enumerate(frames)]
    return out


def decode(frames, **kw):
    dec = wb3_frames.Decoder()
    samples = [s for f in frames if (s := dec.feed(*f[:3], **(f[3] if len(f) > 3 else {}))) is not None]
    last = dec.flush()
    return samples + ([last] if last else []), dec.stats


def test_dbc_matches_the_virtual_labs_wb3_and_table_i():
    w = tomllib.loads((REPO / "sim_models" / "defaults.toml").read_text())["wb3"]
    np.testing.assert_allclose(p.full_scale("gyr"), np.radians(w["gyro_range_deg_s"]), rtol=1e-15)
    np.testing.assert_allclose(p.full_scale("acc"), w["acc_range_m_s2"], rtol=1e-15)
    np.testing.assert_allclose(p.full_scale("mag"), w["mag_range_uT"], rtol=1e-15)
    for t in p.triads().values():
        assert t.max_raw == 2 ** w["bits"] - 1 and (t.zero == 2 ** (w["bits"] - 1)).all()
    db = p.database()
    assert all(m.length <= 8 and not m.is_extended_frame for m in db.messages)
    assert db.get_message_by_name("WB3_Gyro").cycle_time == 5 and db.dbc.attributes["Baudrate"].value == p.BITRATE


def test_bus_load_fits_a_1_mbit_bus():
    assert p.frame_bits(8) == 135  # the classic worst case for 8 data bytes, 11-bit identifier
    assert p.frame_bits(0) == 55
    load = p.bus_load()
    assert load == pytest.approx((3 * p.frame_bits(7) + p.frame_bits(8) + p.frame_bits(4) / 20) * 200 / 1e6)
    quoted, half = documented("docs/hardware.md", r"per 20 samples = ([\d.]+) % of 1 Mb/s at 200 Hz")
    assert abs(100 * load - quoted) <= half  # what docs/hardware.md says
    quoted, half = documented("docs/hardware.md", r"the same frames would fit at 1 kHz \((\d+) %\)")
    assert abs(100 * p.bus_load(1000.0) - quoted) <= half


def test_counts_round_trip_through_cantools_and_match_its_scaling(rng):
    counts = random_counts(rng, 300)
    samples, stats = decode(frames_of(counts, first_counter=65500))  # the counter wraps inside
    assert stats.samples == 300 and stats.lost_frames == 0 and stats.dropped_samples == 0
    assert [s.seq for s in samples] == list(range(65500, 65800))
    arrays = p.samples_to_arrays(samples)
    for k in p.TRIADS:
        np.testing.assert_array_equal(arrays[k], counts[k])
    msg = p.database().get_message_by_name("WB3_Gyro")
    data = msg.encode({"Counter": 1, "GyroX": 0, "GyroY": 2048, "GyroZ": 4095}, scaling=False)
    scaled = msg.decode(data)  # cantools' own raw * scale + offset
    ours = p.to_physical(np.array([[0, 2048, 4095]]), "gyr")[0]
    np.testing.assert_allclose(ours, [scaled["GyroX"], scaled["GyroY"], scaled["GyroZ"]], rtol=0, atol=1e-12)
    assert ours[1] == 0.0


def test_to_counts_refuses_values_off_the_grid_or_out_of_range():
    t = p.triads()["acc"]
    on_grid = (np.array([[0, 1, -5]]) * t.scale)
    np.testing.assert_array_equal(p.to_counts(on_grid, "acc"), [[2048, 2049, 2043]])
    with pytest.raises(ImubenchError, match="acc sample 0: .* not a whole number of WB-3 counts"):
        p.to_counts(on_grid + 0.3 * t.scale, "acc")
    np.testing.assert_array_equal(p.to_counts(on_grid + 0.3 * t.scale, "acc", quantise=True), [[2048, 2049, 2043]])
    with pytest.raises(ImubenchError, match="acc sample 1: .* outside the WB-3 range"):
        p.to_counts(np.array([[0, 0, 0], [0, 0, 25.0]]), "acc", quantise=True)


def test_smallest_three_quaternion_keeps_0_01_deg_everywhere(rng):
    q = random_quats(rng, 20000)
    near_180 = rot.from_rotvec(rng.normal(size=(2000, 3)) * 1e-3 + np.array([math.pi, 0, 0]))
    q = np.vstack([q, near_180, [[1, 0, 0, 0], [0, 0, 0, 1], [0.5, 0.5, -0.5, 0.5]]])
    largest, small = p.quat_to_fields(q)
    back, valid = p.fields_to_quat(largest, small)
    assert valid.all()
    err = np.degrees(rot.angle_between(q, back))
    bound, _ = documented("docs/hardware.md", r"keeps its error under ([\d.]+) deg everywhere on SO\(3\)")
    assert err.max() < bound  # bound: 2 |dq| with |dq| <= 7.4e-5
    quoted, half = documented("docs/hardware.md", r"about ([\d.]+) deg RMS \(test over 20,000 random")
    assert abs(np.sqrt(np.mean(err**2)) - quoted) <= half
    _, valid = p.fields_to_quat(np.array([0, 2]), np.array([[16383, 16383, 16383], [100, -20, 5]]))
    assert valid.tolist() == [False, True]


def test_decoder_counts_bad_input_and_emits_only_whole_samples(rng):
    counts = random_counts(rng, 40)
    sent_q = random_quats(rng, 40)
    quat = p.quat_to_fields(sent_q)
    good = frames_of(counts, quat)
    per = [f for f in good if f[1] != 0x110]
    assert len(per) == 40 * 4
    bad = []
    for f in good:
        t, i, d = f
        k = round((t - 1000.0) / 0.005)
        if k in (10, 11, 12):  # three samples lost altogether
            continue
        if k == 5 and i == 0x101:  # sample 5 loses its accelerometer frame
            continue
        if k == 7 and i == 0x103:  # sample 7 loses its attitude frame
            continue
        if k == 20 and i == 0x102:  # sample 20's magnetometer frame arrives short
            d = d[:5]
        bad.append((t, i, d))
        if k == 25 and i == 0x100:
            bad.append((t, i, d))  # a repeated frame
    bad += [(1000.3, 0x7FF, b"\x01\x02"), (1000.3, 0x100, bytes(7), {"is_extended_id": True}),
            (1000.3, 0, b"", {"is_error_frame": True}), (1000.3, 0x100, b"", {"is_remote_frame": True})]
    bad.sort(key=lambda f: f[0])
    invalid_q = p.database().get_message_by_name("WB3_Quat").encode(
        {"Counter": 30, "QuatLargest": 0, "QuatA": 16383, "QuatB": 16383, "QuatC": 16383}, scaling=False)
    bad = [(t, i, invalid_q if (i == 0x103 and round((t - 1000.0) / 0.005) == 30) else d, *rest) for t, i, d, *rest in bad]
    samples, st = decode(bad)
    seqs = [s.seq for s in samples]
    assert seqs == [k for k in range(40) if k not in (5, 10, 11, 12, 20)]
    assert st.dropped_samples == 3 and st.incomplete_samples == 2 and st.gaps[0][2] == 3
    assert st.missing_frames == 2 + 1  # sample 5's accelerometer, sample 20's magnetometer, sample 7's attitude
    assert st.lost_frames == 3 * 4 + 3
    assert st.malformed == {"WB3_Mag": 1} and st.late_frames == 1
    assert st.unknown_ids == {0x7FF: 1, 0x100: 1} and st.error_frames == 1 and st.remote_frames == 1
    arrays = p.samples_to_arrays(samples)
    for k in p.TRIADS:
        np.testing.assert_array_equal(arrays[k], counts[k][seqs])  # every emitted sample is the sent one
    assert not arrays["has_quat"][seqs.index(7)]
    imu, att = p.to_series(arrays, stats=st)
    assert st.invalid_quaternions == 1 and len(att) == len(samples) - 2
    with_q = [k for k in seqs if k not in (7, 30)]
    assert np.degrees(rot.angle_between(att.q_wxyz, sent_q[with_q])).max() < 0.0086


def test_counter_unwraps_across_a_gap_longer_than_its_range(rng):
    counts = random_counts(rng, 4)
    frames = frames_of({k: v[:2] for k, v in counts.items()})
    gap_samples = 70000  # 350 s at 200 Hz, beyond the 16-bit counter's 327.68 s
    later = frames_of({k: v[2:] for k, v in counts.items()}, first_counter=gap_samples + 2, t0=1000.0 + (gap_samples + 2) * 0.005)
    samples, st = decode(frames + later)
    assert [s.seq for s in samples] == [0, 1, gap_samples + 2, gap_samples + 3]
    assert st.dropped_samples == gap_samples
