"""WB-3 over CAN: logs, the emulator, the driver and the recorder on python-can's virtual bus."""

import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time

import can
import numpy as np
import pytest
from formats_data import wb3_imu

from imubench import io
from imubench.cli.main import main
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.hwdrivers.wb3.driver import DriverSettings, Wb3Emulator, bus_factory
from imubench.hwdrivers.wb3.recorder import RecordPaths, record
from imubench.io import can_log, wb3_frames
from imubench.io import wb3_protocol as protocol

EPOCH = 1_767_225_600.0  # 2026-01-01T00:00:00Z
FAST = DriverSettings(recv_timeout_s=0.01, silence_timeout_s=0.15, reconnect_delay_s=0.05)
_channels = itertools.count()


def channel():
    return f"imubench-test-{os.getpid()}-{next(_channels)}"


def stream(n=400, t0=EPOCH, seed=5):
    imu = wb3_imu(seed, n)
    imu = ImuSeries(imu.t_s - imu.t_s[0] + t0, imu.gyr_rad_s, imu.acc_m_s2, imu.mag_uT, frame=imu.frame, clock=imu.clock)
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return imu, AttitudeSeries(imu.t_s, q / np.linalg.norm(q, axis=1, keepdims=True), protocol.EARTH, protocol.SENSOR)


@pytest.mark.parametrize("suffix, tol", [(".can.csv", 0.0), (".blf", 2e-6), (".asc", 1e-6), (".log", 1e-6)])
def test_can_log_round_trip_in_every_format(tmp_path, suffix, tol):
    imu, att = stream()
    path = tmp_path / f"wb3{suffix}"
    io.write(imu, path, attitude=att)
    assert io.detect(path).name == "wb3-can"
    rec = io.read(path)
    out = rec.pick(ImuSeries, "imu")
    np.testing.assert_array_equal(out.gyr_rad_s, imu.gyr_rad_s)
    np.testing.assert_array_equal(out.acc_m_s2, imu.acc_m_s2)
    np.testing.assert_array_equal(out.mag_uT, imu.mag_uT)
    if suffix != ".asc":  # ASC stamps are relative to a local-time date header with millisecond resolution
        np.testing.assert_allclose(out.t_s, imu.t_s, rtol=0, atol=tol)
    else:
        np.testing.assert_allclose(np.diff(out.t_s), np.diff(imu.t_s), rtol=0, atol=tol)
    from imubench.core import rotations as rot

    assert np.degrees(rot.angle_between(rec.pick(AttitudeSeries).q_wxyz, att.q_wxyz)).max() < 0.0086
    meta = rec.metadata["wb3_can"]
    assert meta["lost_frames"] == 0 and meta["samples"] == len(imu) and meta["absolute_time"]


def test_blf_refuses_times_it_cannot_keep(tmp_path):
    imu, _ = stream(t0=3.0)
    with pytest.raises(ImubenchError, match="BLF keeps absolute times only after 1990"):
        io.write(imu, tmp_path / "x.blf")
    assert not (tmp_path / "x.blf").exists()


def test_text_log_cut_mid_line_reads_up_to_the_last_whole_frame(tmp_path):
    imu, _ = stream(50)
    path = tmp_path / "w.can.csv"
    io.write(imu, path)
    text = path.read_text()
    path.write_text(text[: len(text) - 7])  # the last frame's line cut in half
    rec = io.read(path)
    meta = rec.metadata["wb3_can"]
    assert meta["truncated_last_line"] and len(rec.pick(ImuSeries)) == 49  # the last sample lost its magnetometer frame
    assert meta["incomplete_samples"] == 1
    np.testing.assert_array_equal(rec.pick(ImuSeries).gyr_rad_s, imu.gyr_rad_s[:49])


def test_a_log_without_wb3_frames_is_an_error(tmp_path):
    path = tmp_path / "other.can.csv"
    with can.CSVWriter(str(path)) as w:
        for k in range(10):
            w.on_message_received(can.Message(timestamp=EPOCH + k, arbitration_id=0x321, data=b"\x00" * 8, is_extended_id=False))
    with pytest.raises(ImubenchError, match="other.can.csv: expected WB-3 frames .* found 0 complete samples in 10 frames"):
        io.read(path)


def run_recorder(log, chan, **kw):
    out = {}
    stop = threading.Event()
    th = threading.Thread(target=lambda: out.update(summary=record(bus_factory("virtual", chan), log, stop=stop, settings=FAST, **kw)))
    th.start()
    time.sleep(0.1)
    return th, stop, out


def wait_for_frames(path, frames, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.exists() and sum(1 for _ in open(path)) - 1 >= frames:
            return
        time.sleep(0.05)
    raise AssertionError(f"{path} did not reach {frames} frames")


def test_emulator_to_recorder_loses_nothing_and_decodes_what_was_sent(tmp_path):
    imu, att = stream(600)
    chan = channel()
    log = tmp_path / "rec" / "wb3.can.csv"
    log.parent.mkdir()
    th, stop, out = run_recorder(log, chan)
    tx = can.Bus(interface="virtual", channel=chan)
    sent = Wb3Emulator(tx, imu, att, speed=4.0, first_counter=65400).run()  # 3 s of data in 0.75 s; the counter wraps
    wait_for_frames(log, sent.frames)
    stop.set()
    th.join()
    tx.shutdown()
    s = out["summary"]
    assert sent.samples == 600 and s.samples_written == 600 and s.stats.lost_frames == 0 and s.stats.frames == sent.frames
    got = io.read(RecordPaths.for_log(log).imu).pick(ImuSeries)
    np.testing.assert_array_equal(got.gyr_rad_s, imu.gyr_rad_s)
    np.testing.assert_array_equal(got.mag_uT, imu.mag_uT)
    # the emulator never sends ahead of its 4x schedule: no sample arrives before its time
    assert ((got.t_s - got.t_s[0]) >= (imu.t_s - imu.t_s[0]) / 4.0 - 2e-3).all()
    raw = io.read(log)
    np.testing.assert_array_equal(raw.pick(ImuSeries).acc_m_s2, imu.acc_m_s2)
    summary = json.loads(RecordPaths.for_log(log).summary.read_text())
    assert summary["decoder"]["lost_frames"] == 0 and summary["samples_written"] == 600


class FlakyBus(can.BusABC):
    """A virtual bus that raises a CanError once, after ``fail_after`` frames (a lost connection)."""

    def __init__(self, channel, fail_after, state):
        self._bus = can.Bus(interface="virtual", channel=channel)
        self._fail_after, self._state, self._n = fail_after, state, 0
        super().__init__(channel=channel)

    def _recv_internal(self, timeout):
        if self._fail_after is not None and self._n >= self._fail_after and not self._state.get("failed"):
            self._state["failed"] = True
            raise can.CanOperationError("USB adapter unplugged")
        msg = self._bus.recv(timeout)
        self._n += msg is not None
        return msg, False

    def send(self, msg, timeout=None):
        self._bus.send(msg, timeout)

    def shutdown(self):
        self._bus.shutdown()
        super().shutdown()


def test_recorder_survives_bad_frames_a_lost_connection_and_a_silent_device(tmp_path):
    imu, att = stream(400)
    chan, state, opened = channel(), {}, []

    def factory():
        opened.append(time.monotonic())
        if len(opened) == 2:
            raise can.CanInitializationError("adapter not ready")  # the first reconnect attempt fails
        return FlakyBus(chan, 300 if len(opened) == 1 else None, state)

    log = tmp_path / "wb3.blf"
    stop, out, events = threading.Event(), {}, []
    th = threading.Thread(target=lambda: out.update(s=record(factory, log, stop=stop, settings=FAST, on_event=events.append)))
    th.start()
    time.sleep(0.1)
    tx = can.Bus(interface="virtual", channel=chan)
    first = {k: v[:200] for k, v in protocol.series_to_counts(imu).items()}
    tx.send(can.Message(arbitration_id=0x555, data=b"\x01", is_extended_id=False))  # unknown
    tx.send(can.Message(arbitration_id=0x100, data=b"\x01\x02", is_extended_id=False))  # malformed
    tx.send(can.Message(is_error_frame=True))
    Wb3Emulator(tx, ImuSeries(imu.t_s[:200], imu.gyr_rad_s[:200], imu.acc_m_s2[:200], imu.mag_uT[:200]), speed=8.0).run()
    time.sleep(0.6)  # silent device; meanwhile the bus error after frame 300 and the reconnects happen
    rest = ImuSeries(imu.t_s[200:], imu.gyr_rad_s[200:], imu.acc_m_s2[200:], imu.mag_uT[200:])
    Wb3Emulator(tx, rest, speed=8.0, first_counter=200).run()
    time.sleep(0.5)
    stop.set()
    th.join()
    tx.shutdown()
    s = out["s"]
    kinds = [e.kind for e in s.events]
    assert "bus-error" in kinds and "connect-failed" in kinds and "reconnected" in kinds and "silent" in kinds
    assert s.stats.unknown_ids == {0x555: 1} and s.stats.malformed == {"WB3_Gyro": 1} and s.stats.error_frames == 1
    got = io.read(RecordPaths.for_log(log).imu).pick(ImuSeries)
    counts = protocol.series_to_counts(got)
    sent = protocol.series_to_counts(imu)
    # whatever arrived is exactly what was sent; what did not is counted
    seq_got = [int(np.flatnonzero((sent["gyr"] == g).all(1) & (sent["acc"] == a).all(1))[0]) for g, a in zip(counts["gyr"], counts["acc"])]
    assert seq_got == sorted(seq_got)
    assert len(seq_got) + s.stats.dropped_samples + s.stats.incomplete_samples == 400
    assert s.samples_written == len(got) >= 100
    assert np.array_equal(first["gyr"][seq_got[0]], counts["gyr"][0])


KILLED = r"""
import sys, can, numpy as np
sys.path.insert(0, sys.argv[3])
from test_wb3_can import stream
from imubench.hwdrivers.wb3.driver import Wb3Emulator, bus_factory
from imubench.hwdrivers.wb3.recorder import record
import threading
imu, att = stream(4000)
tx = can.Bus(interface="virtual", channel="killed")
def play():
    import time; time.sleep(0.2)
    Wb3Emulator(tx, imu, att, speed=1.0).run()
threading.Thread(target=play, daemon=True).start()
print("recording", flush=True)
record(bus_factory("virtual", "killed"), sys.argv[1] + "/wb3" + sys.argv[2], overwrite=True)
"""


@pytest.mark.parametrize("suffix", [".blf", ".asc"])
def test_a_killed_recorder_leaves_logs_that_load(tmp_path, suffix):
    tests = os.path.dirname(__file__)
    old = RecordPaths.for_log(tmp_path / f"wb3{suffix}")  # a previous run's files, replaced with --force
    for p in (old.log, old.imu, old.summary):
        p.write_text("the previous run")
    proc = subprocess.Popen([sys.executable, "-c", KILLED, str(tmp_path), suffix, tests], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "recording"
    time.sleep(2.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    imu, _ = stream(4000)
    paths = RecordPaths.for_log(tmp_path / f"wb3{suffix}")
    assert not paths.summary.exists()  # only the summary is missing: the previous run's is not left beside the new logs
    decoded = io.read(paths.imu).pick(ImuSeries)
    raw = io.read(paths.log)
    n, m = len(decoded), len(raw.pick(ImuSeries))
    assert n > 200 and m > 200  # about 2 s at 200 Hz
    np.testing.assert_array_equal(decoded.gyr_rad_s, imu.gyr_rad_s[:n])
    np.testing.assert_array_equal(raw.pick(ImuSeries).mag_uT, imu.mag_uT[:m])
    meta = raw.metadata["wb3_can"]
    assert meta["dropped_samples"] == 0 and meta["gaps"] == []  # nothing lost inside; at most the cut-off last sample
    assert meta["incomplete_samples"] <= 1 and meta["missing_frames"] <= 4
    if suffix == ".blf":
        assert raw.metadata["wb3_can"]["absolute_time"] is False  # the header is written at the end
    else:
        assert abs(raw.pick(ImuSeries).t_s[0] - decoded.t_s[0]) < 2.0


def test_record_and_emulate_cli(tmp_path, capsys):
    imu, att = stream(300)
    chan = channel()
    src = tmp_path / "src.can.csv"
    io.write(imu, src, attitude=att)
    th = threading.Thread(target=lambda: (time.sleep(0.3), main(["-q", "emulate", "wb3", "--interface", "virtual", "--channel", chan,
                                                                  "--from", str(src), "--speed", "0"])))
    th.start()
    out = tmp_path / "rec.asc"
    assert main(["record", "wb3", "--interface", "virtual", "--channel", chan, "--out", str(out), "--duration", "1.5"]) == 0
    th.join()
    printed = capsys.readouterr().out
    assert "recorded 300 samples" in printed and "lost 0" in printed
    got = io.read(tmp_path / "rec.imu.csv").pick(ImuSeries)
    np.testing.assert_array_equal(got.acc_m_s2, imu.acc_m_s2)
    assert main(["-q", "record", "wb3", "--interface", "virtual", "--channel", chan, "--out", str(out), "--duration", "0.1"]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err


def test_simulated_folder_holds_the_wb3_as_a_can_log(tmp_path):
    from imubench.sim import load_trial, parse_overrides, simulate, write_folder

    sim = simulate(load_trial("static", {"duration_s": 4.0}), 1)
    folder = write_folder(sim, tmp_path / "s")
    rec = io.read(folder / "wb3.can.csv")
    imu = rec.pick(ImuSeries, "imu")
    np.testing.assert_array_equal(imu.t_s, sim.wb3.t_s)
    np.testing.assert_array_equal(imu.gyr_rad_s, sim.wb3.gyr_rad_s)
    np.testing.assert_array_equal(imu.mag_uT, sim.wb3.mag_uT)
    assert rec.pick(AttitudeSeries).parent == protocol.EARTH
    assert json.loads((folder / "manifest.json").read_text())["devices"]["wb3"]["file"] == "wb3.can.csv#imu"
    other = write_folder(simulate(load_trial("static", parse_overrides(["duration_s=4", "wb3.bits=16"])), 1), tmp_path / "t")
    assert (other / "wb3.imu.csv").exists() and not (other / "wb3.can.csv").exists()


def test_decoded_samples_reach_the_file_while_the_bus_is_quiet(tmp_path):
    imu, att = stream(100)
    chan = channel()
    log = tmp_path / "q.can.csv"
    th, stop, out = run_recorder(log, chan)
    tx = can.Bus(interface="virtual", channel=chan)
    Wb3Emulator(tx, imu, att, speed=None).run()
    time.sleep(0.6)  # no frame for three flush intervals; the recorder is still running
    rows = io.read(RecordPaths.for_log(log).imu).pick(ImuSeries)
    stop.set()
    th.join()
    tx.shutdown()
    assert len(rows) == 100  # a quiet bus closes the last sample too
    assert out["summary"].samples_written == 100 and out["summary"].stats.lost_frames == 0


def test_a_bus_that_cannot_be_opened_is_a_clear_error(tmp_path, capsys):
    assert main(["-q", "record", "wb3", "--interface", "no-such-interface", "--channel", "x", "--out", str(tmp_path / "w.asc"),
                 "--duration", "1"]) == 2
    assert "cannot open the CAN bus" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # nothing created

@pytest.mark.hardware
def test_a_real_wb3(tmp_path):
    interface, chan = os.environ.get("IMUBENCH_CAN_INTERFACE"), os.environ.get("IMUBENCH_CAN_CHANNEL")
    if not interface or not chan:
        pytest.skip("set IMUBENCH_CAN_INTERFACE and IMUBENCH_CAN_CHANNEL to the bus the WB-3 is on")
    s = record(bus_factory(interface, chan), tmp_path / "wb3.blf", duration_s=10.0)
    assert s.samples_written > 10 * 190 and s.stats.lost_frames == 0 and not s.stats.malformed
    imu = io.read(RecordPaths.for_log(tmp_path / "wb3.blf").imu).pick(ImuSeries)
    assert abs(np.median(np.linalg.norm(imu.acc_m_s2, axis=1)) - 9.81) < 0.5


def test_score_reads_a_wb3_can_log_raw_through_a_filter_or_its_onboard_attitude(tmp_path):
    from imubench.sim import load_trial, simulate, write_folder

    folder = write_folder(simulate(load_trial("C"), 2), tmp_path / "C")
    ref, log = str(folder / "vicon.csv"), str(folder / "wb3.can.csv")
    for device, extra in ((f"wb3={log}", ["--filter", "wb3"]), (f"onboard={log}#attitude", [])):
        out = tmp_path / f"{device.split('=')[0]}.json"
        assert main(["-q", "score", "--reference", ref, "--device", device, *extra, "--method", "fast", "--json", str(out)]) == 0
        doc = json.loads(out.read_text())
        (dev,) = doc["devices"].values()
        assert dev["total_rmse_deg"] < 3.0
    # the on-board attitude is the wb3 estimator's at its defaults: both routes score the same
    a = json.loads((tmp_path / "wb3.json").read_text())["devices"]["wb3"]["total_rmse_deg"]
    b = json.loads((tmp_path / "onboard.json").read_text())["devices"]["onboard"]["total_rmse_deg"]
    assert abs(a - b) < 0.01


@pytest.mark.fuzz
@pytest.mark.parametrize("suffix", [".blf", ".asc", ".log"])
def test_damaged_can_logs_give_only_imubench_errors(tmp_path_factory, suffix):
    from conftest import fuzz_examples
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
    from test_io_corruption import byte_mutation, check

    folder = tmp_path_factory.mktemp(suffix.strip("."))
    imu, att = stream(60)
    io.write(imu, folder / f"valid{suffix}", attitude=att)
    original = (folder / f"valid{suffix}").read_bytes()
    path = folder / f"bad{suffix}"

    @settings(max_examples=fuzz_examples(40), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(data=st.data())
    def run(data):
        path.write_bytes(data.draw(byte_mutation(original)))
        check(path)

    run()


@pytest.mark.parametrize("ms", [5, 11, 99, 500])
@pytest.mark.parametrize("writer", ["imubench", "python-can"])
def test_asc_start_time_keeps_its_milliseconds(tmp_path, monkeypatch, ms, writer):
    # python-can 4.6 writes 5 ms as ":20.5", which its reader takes for 500 ms; imubench writes
    # three digits, and reads such files as the writer meant them
    import can

    from imubench.io import can_log

    if writer == "python-can":
        monkeypatch.setitem(can_log.WRITERS, ".asc", (can.ASCWriter, False))
    imu, att = stream(t0=EPOCH + ms / 1000)
    path = tmp_path / "wb3.asc"
    io.write(imu, path, attitude=att)
    header = next(line for line in path.read_text().splitlines() if line.lower().startswith("begin triggerblock"))
    assert header.endswith(f":00.{ms:03d} 2026") == (writer == "imubench" or ms == 500), header
    out = io.read(path).pick(ImuSeries, "imu")
    np.testing.assert_allclose(out.t_s[0], imu.t_s[0], rtol=0, atol=1e-3)  # the header keeps milliseconds


def test_the_log_writers_bit_rate_is_the_protocols():
    from imubench.io import can_log

    assert can_log.BITRATE == protocol.BITRATE


@pytest.fixture(scope="module")
def trial_log(tmp_path_factory):
    """A simulated trial's WB-3 CAN log (python-can CSV, as the virtual lab writes it)."""
    from imubench.sim import load_trial, simulate, write_folder

    out = tmp_path_factory.mktemp("log") / "A"
    write_folder(simulate(load_trial("A"), 3), out)
    return out / "wb3.can.csv"


def test_bulk_unpacking_equals_cantools_on_every_frame_of_a_trial(trial_log):

    frames, _ = can_log._messages(trial_log)
    db = protocol.database()
    assert len(frames) > 70_000
    for m in db.messages:
        rows = np.flatnonzero(frames.ids == m.frame_id)
        assert len(rows) > 0
        ours = wb3_frames.unpack(m.name, frames.data[rows])
        for k, row in enumerate(rows.tolist()):
            theirs = m.decode(bytes(frames.data[row, : frames.dlc[row]]), scaling=False, decode_choices=False)
            assert {s: int(ours[s][k]) for s in theirs} == theirs
        packed = wb3_frames.pack(m.name, ours)  # and packing gives the frames back
        np.testing.assert_array_equal(packed[:, : m.length], frames.data[rows, : m.length])


def test_the_csv_log_is_read_as_python_can_reads_it(trial_log):
    import can

    frames, _ = can_log._messages(trial_log)
    with open(trial_log) as fh:
        theirs = list(can.CSVReader(fh))
    ref = can_log._frames_of(theirs)
    for name in ("t_s", "ids", "data", "dlc", "extended", "error", "remote"):
        np.testing.assert_array_equal(getattr(frames, name), getattr(ref, name), err_msg=name)


@pytest.mark.parametrize("cell", ["", "NaN", "null"])
def test_a_csv_log_with_a_timestamp_that_is_no_number_goes_to_python_can(trial_log, tmp_path, cell):
    """pyarrow reads an empty, "NaN" or "null" cell as a null, whose slot in the buffer holds no timestamp: the
    bulk reader must not take it (it once read such a frame as time 0); python-can's reader decides."""
    import can

    lines = trial_log.read_text().splitlines(keepends=True)
    lines[500] = cell + lines[500][lines[500].index(","):]
    damaged = tmp_path / f"damaged{len(cell)}.can.csv"
    damaged.write_text("".join(lines))
    assert can_log._csv_frames(damaged) is None
    try:
        with open(damaged) as fh:
            theirs = can_log._frames_of(list(can.CSVReader(fh)))
    except ValueError:  # python-can cannot read the cell: ours names its line
        with pytest.raises(ImubenchError, match="line 501"):
            can_log.read(damaged)
        return
    frames, _ = can_log._messages(damaged)  # python-can reads it (as NaN): the frames are python-can's
    np.testing.assert_array_equal(frames.t_s, theirs.t_s)
    assert np.isnan(frames.t_s[499])


def _streaming(frames):

    samples, stats = wb3_frames.decode_stream(frames)
    return protocol.samples_to_arrays(samples), stats


@pytest.mark.parametrize("damage", ["none", "first and last samples cut", "attitude frames lost", "a gap"])
def test_bulk_decoding_equals_the_streaming_decoder(trial_log, damage):
    """Bulk decoding gives the streaming decoder's samples and statistics, or declines (a gap) and leaves the log to it."""
    import dataclasses


    frames, _ = can_log._messages(trial_log)
    keep = np.ones(len(frames), bool)
    if damage == "first and last samples cut":
        keep[:2] = keep[-1:] = False
    elif damage == "attitude frames lost":
        keep[np.flatnonzero(frames.ids == 0x103)[::37]] = False
    elif damage == "a gap":
        keep[5000:5400] = False
    frames = dataclasses.replace(frames, **{f.name: getattr(frames, f.name)[keep] for f in dataclasses.fields(frames)})
    bulk = wb3_frames.decode_bulk(frames)
    if damage == "a gap":
        assert bulk is None
        return
    arrays, stats = bulk
    ref_arrays, ref_stats = _streaming(frames)
    assert arrays.keys() == ref_arrays.keys()
    for k in arrays:
        np.testing.assert_array_equal(arrays[k], ref_arrays[k], err_msg=k)
    assert stats.as_dict() == ref_stats.as_dict()
    if damage != "none":
        assert stats.missing_frames + stats.incomplete_samples > 0


@pytest.mark.parametrize("write_samples", [None, 100])
def test_bulk_writing_equals_python_can_frame_by_frame(tmp_path, monkeypatch, write_samples):
    """The bulk encoder's frames are cantools' encoding of the samples' fields (and of status frames that flag the
    sensors saturated since the previous one), and the CSV log is the one python-can's CSVWriter writes from them,
    byte for byte, also when it is written in many blocks of samples (the counter starting off a status block)."""
    from imubench.estimators import estimate
    from imubench.sim import load_trial, simulate

    sim = simulate(load_trial("D"), 2)
    w = sim.wb3
    imu = ImuSeries(w.t_s[:3000], w.gyr_rad_s[:3000], w.acc_m_s2[:3000], w.mag_uT[:3000], frame=w.frame, source=w.source, clock=w.clock)
    att = estimate(imu, "wb3")
    counts = protocol.series_to_counts(imu)
    quat = protocol.quat_to_fields(att.q_wxyz)
    flagged = {name: c.copy() for name, c in counts.items()}
    flagged["gyr"][[5, 1234], 0] = protocol.triads()["gyr"].max_raw  # two saturated samples for the status frames to report
    sample, ids, data, dlc = wb3_frames.encode_bulk(flagged, quat, first_counter=65530)
    db = protocol.database()
    saturated = protocol.saturation_flags(flagged)
    reported = 0
    for j in range(len(ids)):
        msg, k = db.get_message_by_frame_id(int(ids[j])), int(sample[j])
        fields = msg.decode(bytes(data[j, : dlc[j]]), scaling=False, decode_choices=False)
        assert msg.encode(fields, scaling=False) == bytes(data[j, : dlc[j]]) and dlc[j] == msg.length
        assert fields["Counter"] == (65530 + k) % protocol.COUNTER_MOD
        if msg.name in ("WB3_Gyro", "WB3_Accel", "WB3_Mag"):
            name, signals = next((n, sig) for n, (m, sig) in protocol.TRIADS.items() if m == msg.name)
            assert [fields[s] for s in signals] == flagged[name][k].tolist()
        elif msg.name == protocol.QUAT:
            assert [fields[s] for s in ("QuatLargest", "QuatA", "QuatB", "QuatC")] == [quat[0][k], *quat[1][k]]
        else:  # the status frame closes the block of 20 counter values it is in
            block = np.arange(3000)[(65530 + np.arange(3000)) // 20 == (65530 + k) // 20]
            assert (65530 + k) % 20 == 19 and fields["State"] == protocol.STATE_RUNNING and fields["SampleRate"] == 200
            flags = [fields["SatGyro"], fields["SatAccel"], fields["SatMag"]]
            assert flags == [int(saturated[s][block].any()) for s in ("gyr", "acc", "mag")]
            reported += flags[0]
    assert sorted(set(sample.tolist())) == list(range(3000)) and reported == 2
    ours = tmp_path / "ours.can.csv"
    if write_samples is not None:
        monkeypatch.setattr(can_log, "WRITE_SAMPLES", write_samples)
    can_log.write(imu, ours, attitude=att, first_counter=65530)
    theirs = tmp_path / "theirs.csv"
    writer = can.CSVWriter(str(theirs))
    wire = {m.frame_id: protocol.frame_bits(m.length) / protocol.BITRATE for m in protocol.database().messages}
    for t, frames in zip(imu.t_s.tolist(), wb3_frames.encode_samples(counts, quat, first_counter=65530)):
        for i, d in frames:
            writer.on_message_received(can.Message(timestamp=t, arbitration_id=i, data=d, is_extended_id=False))
            t += wire[i]
    writer.stop()
    assert ours.read_bytes() == theirs.read_bytes()


def test_a_csv_log_of_every_length_and_kind_of_frame_is_read_as_python_can_reads_it(tmp_path):
    """Frames of 0 to 8 bytes in any order, standard and extended ids, remote and error frames, written by python-can's
    own CSV writer: the bulk reader (pyarrow and base64 with numpy, a block of rows at a time) gives python-can's frames.
    It once failed with an IndexError on a block whose frames all had no payload."""
    import can

    rng = np.random.default_rng(7)
    path = tmp_path / "mixed.can.csv"
    messages = []
    for k in range(600):
        remote, error = k % 97 == 5, k % 131 == 7  # frames without data: their length 0 as written
        dlc = 0 if remote or error else int(rng.integers(0, 9))
        extended = bool(rng.random() < 0.3)
        messages.append(can.Message(timestamp=1000.0 + 0.001 * k + 1e-7 * rng.random(), arbitration_id=int(rng.integers(0, 1 << (24 if extended else 11))),
                                    is_extended_id=extended, is_remote_frame=remote, is_error_frame=error,
                                    dlc=dlc, data=bytes(rng.integers(0, 256, dlc).tolist())))
    writer = can.CSVWriter(str(path))
    for m in messages:
        writer.on_message_received(m)
    writer.stop()
    with open(path) as fh:
        ref = can_log._frames_of(list(can.CSVReader(fh)))
    fast = can_log._csv_frames(path)
    assert fast is not None  # the bulk reader took it
    for name in ("t_s", "ids", "data", "dlc", "extended", "error", "remote"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)
    assert sorted(set(fast.dlc.tolist())) == list(range(9)) and fast.extended.any() and fast.remote.any() and fast.error.any()
    small = can_log.CSV_BLOCK_BYTES
    try:
        can_log.CSV_BLOCK_BYTES = 4096  # many blocks: the same frames
        blocks = can_log._csv_frames(path)
    finally:
        can_log.CSV_BLOCK_BYTES = small
    for name in ("t_s", "ids", "data", "dlc"):
        np.testing.assert_array_equal(getattr(blocks, name), getattr(ref, name), err_msg=name)
    assert can_log._csv_frames(path.read_bytes()) is not None  # the log's bytes, as a second process hands them over
    lines = path.read_text().splitlines(keepends=True)
    lines[10] = "1000.5,0x12,0,1,0,2,\n"  # a remote frame asking for 2 bytes: its length disagrees with its payload
    asked = tmp_path / "asked.can.csv"
    asked.write_text("".join(lines))
    assert can_log._csv_frames(asked) is None  # the bulk reader declines; python-can's reader decides
    with open(asked) as fh:
        theirs = can_log._frames_of(list(can.CSVReader(fh)))
    frames, _ = can_log._messages(asked)
    np.testing.assert_array_equal(frames.dlc, theirs.dlc)
    lines = path.read_text().splitlines(keepends=True)
    lines[20] = "1000.6,0x1abcdef0,1,0,0,1,AA==\n"  # a 29-bit id spelled in 10 characters: python-can's reader reads it
    wide = tmp_path / "wide.can.csv"
    wide.write_text("".join(lines))
    with open(wide) as fh:
        theirs = can_log._frames_of(list(can.CSVReader(fh)))
    frames, _ = can_log._messages(wide)
    np.testing.assert_array_equal(frames.ids, theirs.ids)
    assert 0x1ABCDEF0 in frames.ids.tolist()
    empty = tmp_path / "empty.can.csv"  # every frame of length 0 (a block whose payloads are all empty)
    writer = can.CSVWriter(str(empty))
    for k in range(5):
        writer.on_message_received(can.Message(timestamp=1.0 + k, arbitration_id=0x123, is_extended_id=False, dlc=0, data=b""))
    writer.stop()
    none = can_log._csv_frames(empty)
    assert none is not None and none.dlc.tolist() == [0] * 5 and (none.data == 0).all()
