"""Random corruption of every format: nothing but ImubenchError escapes, naming the file."""

import dataclasses

import numpy as np
import pytest
from conftest import fuzz_examples
from formats_data import FOLDERS, SUFFIX, write_example
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imubench import io
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries

TEXT = [f for f in sorted(io.FORMATS) if io.FORMATS[f].text]
BINARY = [f for f in sorted(io.FORMATS) if not io.FORMATS[f].text and f not in FOLDERS]
BAD_CELLS = ["", "nan", "NaN", "inf", "-inf", "1e999", "abc", "1,5", " ", "0x10", "--1", "1.2.3", "\u00e9", "1e-400"]
#: errors about the file as a whole, which have no single line to name (each as the reader words it)
WHOLE_FILE = ("empty", "every row is a gap", "expected at least one data row", "unrecognised file format", "section (a line reading",
              "median accelerometer norm", "median magnetometer norm", "no frame has enough visible markers",
              "no frame shows every marker", "cannot infer a frame rate", "the file has none", "samples, got")


@st.composite
def text_mutation(draw, text):
    lines = text.split("\n")
    kind = draw(st.sampled_from(["cell", "truncate", "delete", "duplicate", "swap", "insert", "garbage"]))
    i = draw(st.integers(0, len(lines) - 1))
    if kind == "cell":
        cells = lines[i].split(",")
        j = draw(st.integers(0, len(cells) - 1))
        cells[j] = draw(st.sampled_from(BAD_CELLS) | st.text(max_size=8))
        lines[i] = ",".join(cells)
    elif kind == "truncate":
        return text[: draw(st.integers(0, len(text) - 1))]
    elif kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i])
    elif kind == "swap":
        j = draw(st.integers(0, len(lines) - 1))
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == "insert":
        lines.insert(i, draw(st.text(max_size=30)))
    else:
        pos = draw(st.integers(0, len(text)))
        return text[:pos] + draw(st.text(min_size=1, max_size=20)) + text[pos:]
    return "\n".join(lines)


@st.composite
def byte_mutation(draw, data):
    b = bytearray(data)
    kind = draw(st.sampled_from(["truncate", "flip", "delete", "insert"]))
    if kind == "truncate":
        return bytes(b[: draw(st.integers(0, len(b) - 1))])
    if kind == "flip":
        for _ in range(draw(st.integers(1, 8))):
            b[draw(st.integers(0, len(b) - 1))] = draw(st.integers(0, 255))
        return bytes(b)
    a = draw(st.integers(0, len(b) - 1))
    if kind == "delete":
        return bytes(b[:a] + b[a + draw(st.integers(1, 600)):])
    return bytes(b[:a] + draw(st.binary(min_size=1, max_size=64)) + b[a:])


def check(path):
    try:
        io.read(path)
    except ImubenchError as err:
        msg = str(err)
        assert str(path) in msg, msg
        assert "\n" not in msg
        return msg
    return None


def _rows(recording) -> dict[float, tuple]:
    """Each stream's samples as time -> the values, rounded (an attitude with w >= 0: q and -q are one rotation)."""
    out = {}
    for name, s in recording.streams.items():
        if isinstance(s, AttitudeSeries):
            q = np.where(s.q_wxyz[:, :1] < 0, -s.q_wxyz, s.q_wxyz)
            values = q
        elif isinstance(s, ImuSeries):
            mag = s.mag_uT
            if mag is not None and s.mag_units == "nominal":  # arbitrary units, scaled by the file's median norm: the
                mag = mag / np.linalg.norm(mag, axis=1, keepdims=True)  # direction is each row's own, the scale the file's
            values = np.column_stack([s.gyr_rad_s, s.acc_m_s2] + ([mag] if mag is not None else []))
        else:
            values = s.positions_m.reshape(len(s.t_s), -1)
        for t, v in zip(s.t_s, np.round(np.nan_to_num(values, nan=1e9), 9)):
            out[(name, round(float(t), 9))] = tuple(v)
    return out


def _rescaled(known: dict, rows: dict) -> bool:
    """Whether ``rows`` are ``known`` with every time multiplied by one factor and the values in the same order
    (all but two rows)."""
    def series(d):
        return sorted(d.items())
    a, b = series(known), series(rows)
    if abs(len(a) - len(b)) > 2 or len(a) < 3:
        return False
    n = min(len(a), len(b))
    same_values = sum(x[1] == y[1] for x, y in zip(a[:n], b[:n]))
    t_a = np.array([k[1] for k, _ in a[:n]])
    t_b = np.array([k[1] for k, _ in b[:n]])
    scale = t_b[-1] / t_a[-1] if t_a[-1] else 1.0
    return same_values >= n - 2 and bool(np.allclose(t_b, scale * t_a, rtol=1e-6, atol=1e-6))


def fuzz(fmt, folder, max_examples):
    """Corrupt a valid ``fmt`` file at random ``max_examples`` times; only ImubenchError may escape, a text error
    names its line (or is about the whole file), and a corrupted file that still reads holds no sample that the
    original did not, but for the one or two lines the corruption touched: no silently shifted or invented rows."""
    base = folder / f"valid{SUFFIX[fmt]}"
    write_example(fmt, base)
    text = io.FORMATS[fmt].text
    original = base.read_text() if text else base.read_bytes()
    path = base.with_name(f"bad{SUFFIX[fmt]}")
    known = _rows(io.read(base)) if text else None

    @settings(max_examples=fuzz_examples(max_examples), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(data=st.data())
    def run(data):
        if text:
            path.write_text(data.draw(text_mutation(original)), encoding="utf-8")
        else:
            path.write_bytes(data.draw(byte_mutation(original)))
        msg = check(path)
        if text and msg is not None:
            assert "line " in msg or any(w in msg for w in WHOLE_FILE), msg
        if text and msg is None:
            rows = _rows(io.read(path))
            foreign = [k for k, v in rows.items() if known.get(k) != v]
            if len(foreign) > 2 * max(1, len(io.read(base).streams)):
                # a header's declared rate changed (a digit in "100" Hz): every time rescaled by one factor, no value moved
                assert _rescaled(known, rows), foreign[:5]

    run()


@pytest.mark.fuzz
@pytest.mark.parametrize("fmt", TEXT)
def test_corrupted_text_files(fmt, tmp_path_factory):
    fuzz(fmt, tmp_path_factory.mktemp(fmt), 150)


@pytest.mark.fuzz
@pytest.mark.parametrize("fmt", BINARY)
def test_corrupted_binary_files(fmt, tmp_path_factory):
    fuzz(fmt, tmp_path_factory.mktemp(fmt), 40)


def test_binary_bytes_in_a_csv_name_the_file(tmp_path):
    p = tmp_path / "x.csv"
    p.write_bytes(b"t_s,qw,qx,qy,qz\n0,1,0,0,0\n\xff\xfe1,0,0,0\n")
    with pytest.raises(ImubenchError, match=r"x.csv: line 3: expected UTF-8"):
        io.read(p)


@pytest.mark.parametrize(
    "body, match",
    [
        ("t_s,qw,qx,qy\n0,1,0,0\n", "line 1: expected a attitude CSV header with columns t_s,qw,qx,qy,qz, missing qz"),
        ("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,0\n", "line 3: expected 5 cells"),
        ("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,x,0\n", "line 3: column 'qy': expected a number, got 'x'"),
        ("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,nan,0,0,0\n", "line 3: column 'qw': expected a finite number"),
        ("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,0,0\n0.005,1,0,0,0\n", "line 4: expected strictly increasing timestamps, got decreasing"),
        ("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,0,0,0,0\n", "line 3: expected a unit quaternion"),
        ("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,,0,0,0\n", "line 3: column 'qw': expected a number, got ''"),
        ("", "the file is empty"),
    ],
)
def test_attitude_csv_errors_are_precise(tmp_path, body, match):
    p = tmp_path / "a.csv"
    p.write_text(body)
    with pytest.raises(ImubenchError, match=match):
        io.read(p, format="attitude-csv")


@pytest.mark.parametrize("fmt", ["attitude-csv", "tum", "imu-csv"])
def test_a_stamp_given_twice_is_dropped_with_a_finding_naming_it(tmp_path, fmt):
    """A real file's stamp given twice: the later row dropped (the first kept), the finding naming how many and the first."""
    p = tmp_path / "a.txt"
    rows = {"attitude-csv": ("t_s,qw,qx,qy,qz\n", "{t},1,0,0,0\n"), "tum": ("", "{t} 0 0 0 0 0 0 1\n"),
            "imu-csv": ("t_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n", "{t},0,0,0,0,0,9.81\n")}[fmt]
    stamps = [0.0, 0.01, 0.02, 0.02, 0.03, 0.03, 0.04]
    p.write_text(rows[0] + "".join(rows[1].format(t=t) for t in stamps))
    recording = io.read(p, format=fmt)
    series = next(iter(recording.streams.values()))
    np.testing.assert_array_equal(series.t_s, [0.0, 0.01, 0.02, 0.03, 0.04])
    (finding,) = recording.metadata["findings"]
    assert finding["check"] == "duplicated_stamps" and finding["message"].startswith("2 sample(s) repeat the stamp before them, the first at sample 3")


@pytest.mark.parametrize("kind", ["imu", "attitude", "ic3"])
def test_a_long_table_streamed_reads_as_the_line_parser_reads_it(tmp_path, monkeypatch, kind):
    """Tables over STREAM_BYTES are parsed block by block as they are read: the same columns, line numbers,
    gaps and metadata as the line-by-line parser, and the same error for a damaged row (the streamed path
    leaves such a table to the line parser, which names the line)."""
    from imubench.io import attitude_csv, ic3_log, imu_csv, tables

    rng = np.random.default_rng(5)
    n = 3000
    t = np.cumsum(rng.uniform(0.004, 0.006, n))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    path = tmp_path / f"long.{kind}.csv"
    if kind == "imu":
        imu_csv.write(ImuSeries(t, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)) + 9.8, rng.normal(size=(n, 3)) * 40, frame="wb3"), path)
        read = imu_csv.read
    elif kind == "attitude":
        attitude_csv.write(AttitudeSeries(t, q, parent="earth", child="imu", gap_t_s=t[[10, 11, 2500]] + 1e-4), path)
        read = attitude_csv.read
    else:
        ic3_log.write(AttitudeSeries(t, q, parent="ic3_earth_ned", child="ic3_sensor"), path)
        read = ic3_log.read

    def both(p, *, streamed):
        out = []
        for stream_bytes in (10**12, 0):
            monkeypatch.setattr(tables, "STREAM_BYTES", stream_bytes)
            with monkeypatch.context() as m:
                if streamed and stream_bytes == 0:  # the streamed path never holds the text
                    m.setattr(tables, "read_text_lines", lambda *a, **k: pytest.fail("read line by line"))
                try:
                    out.append(read(p))
                except ImubenchError as err:
                    out.append(str(err))
        return out

    slow, fast = both(path, streamed=True)
    for name, series in slow.streams.items():
        other = fast.streams[name]
        for field in dataclasses.fields(series):
            a, b = getattr(series, field.name), getattr(other, field.name)
            if isinstance(a, np.ndarray):
                np.testing.assert_array_equal(a, b, err_msg=field.name)
            elif field.name != "masks":
                assert a == b, field.name
    assert slow.metadata == fast.metadata
    lines = path.read_text().splitlines(keepends=True)
    lines[1800] = lines[1800].replace(",", ",x", 1)
    path.write_text("".join(lines))
    slow_error, fast_error = both(path, streamed=False)
    assert isinstance(slow_error, str) and slow_error == fast_error and "line 1801" in slow_error


def test_a_long_table_formatted_by_two_processes_is_the_same_text_and_a_childs_error_arrives(tmp_path, monkeypatch):
    from imubench.io import attitude_csv, files, parallel, table_writer

    rng = np.random.default_rng(2)
    q = rng.normal(size=(5000, 4))
    series = AttitudeSeries(np.arange(5000) * 0.01, q / np.linalg.norm(q, axis=1, keepdims=True), parent="earth", child="imu")
    attitude_csv.write(series, tmp_path / "one.csv")
    monkeypatch.setattr(parallel, "can_fork", lambda: True)  # whatever threads other tests left running
    monkeypatch.setattr(parallel, "PARALLEL_ROWS", 100)
    monkeypatch.setattr(table_writer, "WRITE_ROWS", 333)  # blocks that do not divide the halves
    attitude_csv.write(series, tmp_path / "two.csv")
    assert (tmp_path / "one.csv").read_bytes() == (tmp_path / "two.csv").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.csv", "two.csv"]  # no part file left
    cells = [str(v) for v in range(1000)]
    cells[900] = None  # the second half, formatted by the child, cannot be joined
    with pytest.raises(ImubenchError, match="rows 500-999"):
        with files.new_text_file(tmp_path / "three.csv") as fh:
            table_writer.write_rows(fh, ["a"], [cells])
    assert not (tmp_path / "three.csv").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["one.csv", "two.csv"]


def test_a_process_running_other_threads_does_not_fork():
    import threading

    from imubench.io import parallel

    release = threading.Event()
    worker = threading.Thread(target=release.wait)
    worker.start()
    try:
        assert not parallel.can_fork()
    finally:
        release.set()
        worker.join()


def test_a_damaged_ros_bag_message_definition_is_one_line_naming_the_file(tmp_path, monkeypatch):
    """rosbags quotes a whole message definition it cannot parse (a fuzzed bag did that: a multi-line
    AnyReaderError); the error stays one line that names the bag."""
    import rosbags.highlevel

    base = tmp_path / "valid.bag"
    write_example("ros-bag", base)

    def broken(self, *args, **kwargs):
        raise rosbags.highlevel.AnyReaderError("Could not parse:\n'MSG: sensor_msgs/msg/Imu\n\\x00td_msgs/Header header\n'")

    monkeypatch.setattr(rosbags.highlevel.AnyReader, "__enter__", broken)
    msg = check(base)
    assert msg is not None and "not a readable ROS bag: AnyReaderError: Could not parse: 'MSG: sensor_msgs/msg/Imu" in msg


def _ic3(tmp_path, rows, name="ic3.csv"):
    p = tmp_path / name
    p.write_text("host_time_s,yaw_deg,pitch_deg,roll_deg\n" + "".join(f"{0.025 * k},{y},{pi},{r}\n" for k, (y, pi, r) in enumerate(rows)))
    return p


@pytest.mark.parametrize("column, lo, hi", [(0, -180.0, 360.0), (1, -90.0, 90.0), (2, -180.0, 180.0)])
def test_an_inertiacube3_angle_on_its_range_is_read_and_just_past_it_refused_naming_the_line(tmp_path, column, lo, hi):
    """The isense library's ranges (yaw -180..360, pitch -90..90, roll -180..180): each bound is an angle it gives, a hair
    past it is not, and the error names the column, the range and the line."""
    from imubench.io import ic3_log

    for bound in (lo, hi):
        row = [10.0, 5.0, 5.0]
        row[column] = bound
        assert len(ic3_log.read(_ic3(tmp_path, [row, [10.0, 5.0, 5.0]])).streams["ic3"].t_s) == 2
        row[column] = bound + (1e-6 if bound == hi else -1e-6)
        name = ic3_log.COLUMNS[1 + column]
        with pytest.raises(ImubenchError, match=rf"ic3.csv: line 3: column '{name}': expected an angle in degrees within "
                                                rf"\[{lo:g}, {hi:g}\], got {row[column]:.6g}"):
            ic3_log.read(_ic3(tmp_path, [[10.0, 5.0, 5.0], row]))


def test_an_inertiacube3_log_of_radians_is_flagged_from_a_hundred_moving_samples(tmp_path):
    """Angles all within +-pi over 100 samples that move (a span over 0.05 deg) look like radians written as degrees: a
    units finding; 99 samples, a still log, or one angle past pi are no such sign."""
    from imubench.io import ic3_log

    moving = [[0.5 * np.sin(k / 10), 0.2, 0.1] for k in range(100)]
    (finding,) = ic3_log.read(_ic3(tmp_path, moving)).metadata["findings"]
    assert finding["check"] == "units" and "radians written as degrees" in finding["message"] and "over 100 samples" in finding["message"]
    assert "findings" not in ic3_log.read(_ic3(tmp_path, moving[:99])).metadata
    assert "findings" not in ic3_log.read(_ic3(tmp_path, [[0.5 + 0.0001 * k, 0.2, 0.1] for k in range(100)])).metadata
    assert "findings" not in ic3_log.read(_ic3(tmp_path, [*moving[:99], [3.2, 0.2, 0.1]])).metadata
    with pytest.raises(ImubenchError, match="InertiaCube3 log"):  # a log without its roll column says what it expected
        p = tmp_path / "short.csv"
        p.write_text("host_time_s,yaw_deg,pitch_deg\n0,1,2\n")
        ic3_log.read(p)
