"""One contract that every file format passes: round trip, SI units, gaps, no overwrite."""

import numpy as np
import pytest
from conftest import BROAD_02
from formats_data import SUFFIX, write_example

from imubench import io
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries

ALL = sorted(io.FORMATS)


def test_every_format_is_in_the_contract():
    assert set(SUFFIX) == set(io.FORMATS)


@pytest.mark.parametrize("fmt", ALL)
def test_round_trip(fmt, tmp_path):
    path = tmp_path / f"x{SUFFIX[fmt]}"
    written = write_example(fmt, path)
    assert io.detect(path).name == fmt
    rec = io.read(path)
    if fmt == "broad-hdf5":
        imu_in, opt_in = written
        imu_out, opt_out = rec.pick(ImuSeries), rec.pick(AttitudeSeries)
        np.testing.assert_array_equal(imu_out.gyr_rad_s, imu_in.gyr_rad_s)
        np.testing.assert_array_equal(imu_out.mag_uT, imu_in.mag_uT)
        np.testing.assert_allclose(opt_out.t_s, opt_in.t_s, rtol=0, atol=1e-12)
        np.testing.assert_allclose(opt_out.gap_t_s, opt_in.gap_t_s, rtol=0, atol=1e-12)
        np.testing.assert_allclose(opt_out.q_wxyz, opt_in.q_wxyz, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(opt_out.masks["movement"], opt_in.masks["movement"])
        assert "CC BY 4.0" in rec.metadata["attribution"]
        return
    if fmt == "repoimu":  # two streams on one clock; the magnetometer is in arbitrary units: its direction is kept
        imu_in, opt_in = written
        imu_out, opt_out = rec.streams["imu"], rec.streams["vicon"]
        np.testing.assert_array_equal(imu_out.gyr_rad_s, imu_in.gyr_rad_s)
        np.testing.assert_array_equal(imu_out.acc_m_s2, imu_in.acc_m_s2)
        unit = np.linalg.norm(imu_in.mag_uT, axis=1, keepdims=True)
        np.testing.assert_allclose(imu_out.mag_uT / np.linalg.norm(imu_out.mag_uT, axis=1, keepdims=True), imu_in.mag_uT / unit,
                                   rtol=0, atol=1e-12)
        assert imu_out.mag_units == "nominal" and imu_out.clock == opt_out.clock == "repoimu"
        np.testing.assert_array_equal(opt_out.t_s, opt_in.t_s)
        assert rot.angle_between(opt_out.q_wxyz, opt_in.q_wxyz).max() < 1e-9
        assert (opt_out.parent, opt_out.child) == (opt_in.parent, opt_in.child) and "RepoIMU" in rec.metadata["attribution"]
        return
    out = next(iter(rec.streams.values()))
    assert type(out) is type(written)
    np.testing.assert_allclose(out.t_s, written.t_s, rtol=0, atol=1e-12)
    if isinstance(written, AttitudeSeries):
        assert rot.angle_between(out.q_wxyz, written.q_wxyz).max() < 1e-9
        assert (out.parent, out.child) == (written.parent, written.child)
        np.testing.assert_array_equal(out.gap_t_s, written.gap_t_s)
        assert set(out.masks) == set(written.masks)
        for k in written.masks:
            np.testing.assert_array_equal(out.masks[k], written.masks[k])
    elif isinstance(written, ImuSeries):
        np.testing.assert_array_equal(out.gyr_rad_s, written.gyr_rad_s)
        np.testing.assert_array_equal(out.acc_m_s2, written.acc_m_s2)
        if fmt == "ros-bag":  # a bag stores the field in tesla: microtesla -> tesla -> microtesla rounds the last bit
            np.testing.assert_allclose(out.mag_uT, written.mag_uT, rtol=1e-15, atol=0)
        else:
            np.testing.assert_array_equal(out.mag_uT, written.mag_uT)
        assert out.frame == written.frame
    else:
        assert out.names == written.names
        np.testing.assert_array_equal(np.isnan(out.positions_m), np.isnan(written.positions_m))  # gaps kept
        tol = 1e-9 if fmt == "vicon-csv" else 1e-6  # C3D stores float32 millimetres
        np.testing.assert_allclose(out.positions_m, written.positions_m, rtol=0, atol=tol)


@pytest.mark.parametrize("fmt", [f for f in ALL if io.FORMATS[f].write])
def test_writers_never_overwrite(fmt, tmp_path):
    path = tmp_path / f"x{SUFFIX[fmt]}"
    path.write_text("precious recording\n")
    with pytest.raises(ImubenchError, match="refusing to overwrite"):
        write_example(fmt, path)
    assert path.read_text() == "precious recording\n"


def test_imu_csv_without_magnetometer(tmp_path):
    from formats_data import imu

    io.write(imu(mag=False), tmp_path / "i.csv")
    assert io.read(tmp_path / "i.csv").pick(ImuSeries).mag_uT is None


def test_vicon_csv_units_semicolon_and_other_sections(tmp_path):
    text = (
        "Devices\n100\n,,Force\nFrame,Sub Frame,Fx\n,,N\n1,0,3.0\n\n"
        "Trajectories\n100\n,,LF:V0,,,LF:V1,,\nFrame;Sub Frame;X;Y;Z;X;Y;Z\n;;mm;mm;mm;mm;mm;mm\n"
        "5;0;1000,5;-20;3000;;;\n6;0;1001,5;-20;3000;10;20;30\n\n"
    ).replace("Frame;Sub Frame;X;Y;Z;X;Y;Z", "Frame;Sub Frame;X;Y;Z;X;Y;Z")
    # the names line uses ';' too in such an export
    text = text.replace(",,LF:V0,,,LF:V1,,", ";;LF:V0;;;LF:V1;;")
    p = tmp_path / "v.csv"
    p.write_text(text)
    m = io.read(p).pick(MarkerSeries)
    assert m.names == ("V0", "V1")
    np.testing.assert_allclose(m.t_s, [0.04, 0.05])
    np.testing.assert_allclose(m.positions_m[0, 0], [1.0005, -0.02, 3.0])
    assert np.isnan(m.positions_m[0, 1]).all()
    np.testing.assert_allclose(m.positions_m[1, 1], [0.01, 0.02, 0.03])


def test_ic3_log_reads_degrees_as_zyx(tmp_path):
    p = tmp_path / "ic3.ic3.csv"
    p.write_text("host_time_s,yaw_deg,pitch_deg,roll_deg\n0.0,30,10,-5\n0.025,31,10,-5\n")
    att = io.read(p).pick(AttitudeSeries)
    np.testing.assert_allclose(rot.to_euler_zyx(att.q_wxyz[:1], degrees=True), [[30, 10, -5]], atol=1e-9)
    assert att.parent == "ic3_earth_ned"


def test_shipped_broad_trial():
    rec = io.read(BROAD_02)
    opt = rec.pick(AttitudeSeries)
    imu = rec.pick(ImuSeries)
    assert len(imu) == 53240
    assert len(opt) + len(opt.gap_t_s) == 53240 and len(opt.gap_t_s) == 1706
    assert opt.masks["movement"].sum() > 30000
    assert abs(np.median(np.linalg.norm(imu.acc_m_s2, axis=1)) - 9.81) < 0.2


def test_long_tables_parsed_at_once_equal_the_row_by_row_parse(tmp_path, monkeypatch):
    """A long Vicon section (with occluded markers) and a long attitude table read the same through the
    whole-table parsers as row by row; and the one-call formatter writes what repr writes."""
    from imubench.io import table_writer, tables, vicon_csv
    from imubench.sim import load_trial, parse_overrides, simulate

    sim = simulate(load_trial("B", parse_overrides(["vicon.occlusion_rate_hz=0.5", "vicon.occlusion_mean_s=0.3"])), 1)
    path = tmp_path / "v.csv"
    vicon_csv.write(sim.vicon, path, rate_hz=100.0)
    fast = io.read(path).pick(MarkerSeries)
    assert len(fast) > vicon_csv.FAST_ROWS and np.isnan(fast.positions_m).any()
    monkeypatch.setattr(vicon_csv, "FAST_ROWS", 10**9)
    slow = io.read(path).pick(MarkerSeries)
    np.testing.assert_array_equal(fast.t_s, slow.t_s)
    np.testing.assert_array_equal(fast.positions_m, slow.positions_m)
    values = np.array([0.1, 5.0, -0.0, 1e-5, 1e16, 1 / 3, 2.5e-320, np.nan, -7.25])
    assert table_writer.fmt(values) == ["" if np.isnan(v) else repr(float(v)) for v in values]
    assert tables.numeric_rows(["1,2.5,", "3,,4"], 3, empty_ok=[False, True, True]).tolist()[0][:2] == [1.0, 2.5]
    assert tables.numeric_rows(["1,x,3"], 3, empty_ok=[False] * 3) is None  # text: the row-by-row parser names it
    assert tables.numeric_rows(["1,,3"], 3, empty_ok=[False] * 3) is None
    assert tables.numeric_rows(["1,2"], 3, empty_ok=[False] * 3) is None


def test_a_table_of_numbers_reads_back_to_the_bit_in_any_blocks_and_threads(tmp_path, monkeypatch):
    """Numbers alone are written by pyarrow (table_writer._arrow_rows): every float reads back to the same bits (the
    shortest text, as repr's digits: subnormals, -0.0, 1e16, the 1e-7 edge of positional text), NaN as an empty cell
    and booleans as 0/1; blocks of any size and one thread or two give the same text."""
    import io as stdio
    import os

    from imubench.io import table_writer, tables

    rng = np.random.default_rng(3)
    tricky = np.array([0.1, 5.0, -0.0, 0.0, 1e-5, 1e-7, 9.999999999999999e-08, 1e16, 1.2345678901234567e20, 1 / 3,
                       2.5e-320, 5e-324, 1.7976931348623157e308, -7.25, 0.0035, 123456789.0, np.nan])
    values = np.concatenate([tricky, rng.normal(size=5000) * 10.0 ** rng.integers(-12, 12, 5000)])
    flags = rng.random(len(values)) < 0.5
    columns = [values, values[::-1].copy(), flags]

    def text(**patch) -> str:
        patch = {"ARROW_MIN_CELLS": 0, **patch}  # pyarrow's path whatever the table's size
        for name, value in patch.items():
            monkeypatch.setattr(*((table_writer, name, value) if name != "cpu_count" else (os, name, value)))
        out = stdio.StringIO()
        table_writer.append_rows(out, columns)
        monkeypatch.undo()
        return out.getvalue()

    whole = text()
    assert text(ARROW_ROWS=333) == whole and text(ARROW_ROWS=333, cpu_count=lambda: 1) == whole
    small = text(ARROW_MIN_CELLS=10**9)  # under the threshold: repr's text (fmt), the same numbers
    assert small != whole and small.splitlines()[0].split(",")[0] == repr(float(values[0]))
    rows = [line.split(",") for line in whole.splitlines()]
    assert len(rows) == len(values) and {r[2] for r in rows} == {"0", "1"}
    assert rows[len(tricky) - 1][0] == ""  # NaN: an empty cell
    back = tables.numeric_rows([line for line in whole.splitlines()], 3, empty_ok=[True, True, False])
    np.testing.assert_array_equal(tables.numeric_rows(small.splitlines(), 3, empty_ok=[True, True, False]), back)
    nan = np.isnan(values)
    assert np.isnan(back[:, 0]).tolist() == nan.tolist()
    assert back[~nan, 0].view(np.int64).tolist() == values[~nan].view(np.int64).tolist()  # to the bit, -0.0's sign too
    assert back[~nan[::-1], 1].view(np.int64).tolist() == values[::-1][~nan[::-1]].view(np.int64).tolist()
    assert (back[:, 2] == flags).all()


def _refused_naming(read, path, text, message, line):
    """``read`` of a file holding ``text`` is refused with the project's error, naming the file, ``message`` and ``line``."""
    path.write_text(text)
    with pytest.raises(ImubenchError) as info:
        read(path)
    assert message in str(info.value) and str(path) in str(info.value)
    if line is not None:
        assert info.value.line == line


VICON = """Trajectories
100.0
,,LFrame:V0,,,LFrame:V3
Frame,Sub Frame,X,Y,Z,X,Y,Z
,,mm,mm,mm,mm,mm,mm
1,0,12.5,-13.25,64.0,10.5,-53.5,36.25
2,0,130.5,94.75,-70.25,-126.5,-62.25,4.125
3,0,,,,-73.25,-54.5,-31.625
4,0,41.25,104.25,-12.75,136.5,-66.5,35.125
"""


def test_a_vicon_trajectories_section_reads_as_written_in_every_unit_and_delimiter(tmp_path):
    """Frames from 1 at the rate, millimetres to metres, an occluded marker NaN, the short names where unique, the
    subjects and the first frame in the metadata; centimetres, metres and the semicolon-and-decimal-comma form alike."""
    from imubench.io import vicon_csv

    p = tmp_path / "v.csv"
    p.write_text("Devices\n\nOther,stuff\n" + VICON + "\nModel Outputs\n")
    rec = vicon_csv.read(p)
    m = rec.streams["markers"]
    np.testing.assert_allclose(m.t_s, [0.0, 0.01, 0.02, 0.03])
    assert m.names == ("V0", "V3") and (m.frame, m.clock, m.source) == ("vicon_world", "vicon", str(p))
    np.testing.assert_allclose(m.positions_m[1], [[0.1305, 0.09475, -0.07025], [-0.1265, -0.06225, 0.004125]])
    assert np.isnan(m.positions_m[2, 0]).all() and np.isfinite(m.positions_m[2, 1]).all()
    assert rec.metadata["rate_hz"] == 100.0 and rec.metadata["subjects"] == ["LFrame"] and rec.metadata["first_frame"] == 1
    for unit, scale in (("cm", 1e-2), ("m", 1.0)):
        p.write_text(VICON.replace("mm", unit))
        np.testing.assert_allclose(vicon_csv.read(p).streams["markers"].positions_m[0, 0, 0], 12.5 * scale)
    p.write_text(VICON.replace(",", ";").replace(".", ",").replace("100,0", "100,0"))
    semi = vicon_csv.read(p).streams["markers"]
    np.testing.assert_allclose(semi.positions_m[1, 1], [-0.1265, -0.06225, 0.004125])
    p.write_text(VICON.replace("\n1,0,", "\n7,0,").replace("\n2,0,", "\n8,0,").replace("\n3,0,", "\n9,0,").replace("\n4,0,", "\n10,0,"))
    later = vicon_csv.read(p)
    np.testing.assert_allclose(later.streams["markers"].t_s, [0.06, 0.07, 0.08, 0.09])
    assert later.metadata["first_frame"] == 7
    p.write_text(VICON.replace("LFrame:V3", "Wand:V0"))  # the short names collide: the full ones
    assert vicon_csv.read(p).streams["markers"].names == ("LFrame:V0", "Wand:V0")


@pytest.mark.parametrize(("edit", "message", "line"), [
    (lambda s: s.replace("Trajectories", "Trajectorie"), "expected a 'Trajectories' section (a line reading Trajectories)", None),
    (lambda s: "\n".join(s.splitlines()[:5]) + "\n", "the Trajectories section is truncated after its 5 line(s)", 5),
    (lambda s: s.replace("Frame,Sub Frame", "Frame,SubFrame"), "expected the header Frame,Sub Frame,X,Y,Z,X,Y,Z,...", 4),
    (lambda s: s.replace("X,Y,Z,X,Y,Z", "X,Y,Z,X,Y"), "expected the header Frame,Sub Frame,X,Y,Z", 4),
    (lambda s: s.replace("100.0", "0.5"), "expected a frame rate in Hz between 1 and 100000, got 0.5", 2),
    (lambda s: s.replace("100.0", "fast"), "frame rate", 2),
    (lambda s: s.replace(",,LFrame:V0,,,LFrame:V3", ",,LFrame:V0,,,"), "expected a Subject:Marker name above every X,Y,Z triple", 3),
    (lambda s: s.replace(",,LFrame:V0,,,LFrame:V3", ",,LFrame:V0"), "expected 2 marker names (one per X,Y,Z triple)", 3),
    (lambda s: s.replace(",,mm,mm,mm,mm,mm,mm", ",,mm,mm,mm,mm,mm,m"), "expected one unit for every coordinate, one of ['cm', 'm', 'mm']", 5),
    (lambda s: s.replace(",,mm,mm,mm,mm,mm,mm", ",,in,in,in,in,in,in"), "expected one unit for every coordinate", 5),
    (lambda s: s.replace("2,0,130.5", "2,0,130.5,1"), "expected 8 cells as in the header, got 9", 7),
    (lambda s: s.replace("3,0,,,", "3.5,0,,,"), "expected an integer Frame and Sub Frame 0, got 3.5,0", 8),
    (lambda s: s.replace("3,0,,,", "3,1,,,"), "expected an integer Frame and Sub Frame 0, got 3,1", 8),
    (lambda s: s.replace("-54.5", "x"), "V3.Y", 8),
    (lambda s: s.replace("4,0,41.25", "4,0,4125000.0"), "V0.X: a coordinate 4125 m from the origin", 9),
    (lambda s: s.replace("\n3,0,", "\n\n3,0,"), "a blank line inside the Trajectories data: rows go on at line 9", 8),
    (lambda s: "\n".join(s.splitlines()[:5]) + "\n\n", "the Trajectories section has no data rows", 6),
])
def test_each_flaw_of_a_vicon_section_is_named_with_its_line(tmp_path, edit, message, line):
    from imubench.io import vicon_csv

    _refused_naming(vicon_csv.read, tmp_path / "v.csv", edit(VICON), message, line)


def _broad_file(path, n=50, **change):
    """A small BROAD-layout file, with ``change``: a dataset's new value (None: left out) or ``rate``."""
    import h5py

    rng = np.random.default_rng(1)
    q = rng.normal(size=(n, 4))
    data = {"imu_gyr": rng.normal(0, 0.1, (n, 3)), "imu_acc": rng.normal(0, 0.1, (n, 3)) + [0, 0, 9.81],
            "imu_mag": rng.normal(0, 1, (n, 3)) + [20.0, 0, -40.0], "opt_quat": q / np.linalg.norm(q, axis=1, keepdims=True),
            "movement": np.arange(n) % 3 == 0, "opt_pos": rng.normal(size=(n, 3))}
    data["opt_quat"][[4, 5]] = np.nan
    rate = change.pop("rate", 100.0)
    data.update(change)
    with h5py.File(path, "w") as f:
        if rate is not None:
            f.attrs["sampling_rate"] = rate
        for name, value in data.items():
            if value is not None:
                f[name] = value
    return data


def test_a_broad_file_reads_as_written_with_its_gaps_masks_and_positions(tmp_path):
    from imubench.io import broad

    p = tmp_path / "t.hdf5"
    data = _broad_file(p)
    rec = broad.read(p)
    imu, opt = rec.streams["imu"], rec.streams["optical"]
    np.testing.assert_allclose(imu.t_s, np.arange(50) / 100.0)
    np.testing.assert_array_equal(imu.gyr_rad_s, data["imu_gyr"])
    np.testing.assert_array_equal(imu.mag_uT, data["imu_mag"])
    keep = np.ones(50, bool)
    keep[[4, 5]] = False
    np.testing.assert_allclose(opt.t_s, np.arange(50)[keep] / 100.0)
    np.testing.assert_allclose(opt.gap_t_s, [0.04, 0.05])
    np.testing.assert_array_equal(opt.masks["movement"], data["movement"][keep])
    np.testing.assert_array_equal(opt.positions_m, data["opt_pos"][keep])
    assert rec.metadata["rate_hz"] == 100.0 and "CC BY 4.0" in rec.metadata["attribution"]
    assert rec.metadata["findings"][0]["check"] == "reference_clock"
    _broad_file(p, imu_mag=None, movement=None, opt_pos=None)
    bare = broad.read(p)
    assert bare.streams["imu"].mag_uT is None and dict(bare.streams["optical"].masks) == {}
    assert bare.streams["optical"].positions_m is None
    pos = data["opt_pos"].copy()
    pos[7] = np.inf
    _broad_file(p, opt_pos=pos)
    assert np.isnan(broad.read(p).streams["optical"].positions_m[5]).all()  # an infinite position: unknown (sample 7, row 5 kept)


@pytest.mark.parametrize(("change", "message"), [
    ({"rate": None}, "expected a numeric 'sampling_rate' attribute (Hz)"),
    ({"rate": "fast"}, "expected a numeric 'sampling_rate' attribute (Hz)"),
    ({"rate": 0.5}, "expected a sampling_rate in Hz between 1 and 100000, got 0.5"),
    ({"rate": 200000.0}, "expected a sampling_rate in Hz between 1 and 100000, got 200000"),
    ({"imu_gyr": None}, "expected a dataset 'imu_gyr' (a BROAD trial has imu_gyr, imu_acc, imu_mag, opt_quat, movement)"),
    ({"opt_quat": None}, "expected a dataset 'opt_quat'"),
    ({"imu_acc": np.zeros((50, 2))}, "dataset 'imu_acc': expected shape ('N', 3), got (50, 2)"),
    ({"opt_quat": np.zeros(50)}, "dataset 'opt_quat': expected shape ('N', 4), got (50,)"),
    ({"imu_acc": np.zeros((50, 3), dtype=np.int32)}, "dataset 'imu_acc': expected floating-point values in m/s^2, got int32"),
    ({"imu_mag": np.zeros((49, 3))}, "dataset 'imu_mag' has 49 rows, imu_gyr has 50: expected one time base"),
    ({"movement": np.zeros(51, bool)}, "dataset 'movement' has 51 rows, imu_gyr has 50"),
    ({"opt_quat": np.full((50, 4), np.nan)}, "opt_quat has no valid row"),
])
def test_each_flaw_of_a_broad_file_is_named(tmp_path, change, message):
    from imubench.io import broad

    p = tmp_path / "t.hdf5"
    _broad_file(p, **change)
    with pytest.raises(ImubenchError) as info:
        broad.read(p)
    assert message in str(info.value) and str(p) in str(info.value)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_broad_quaternion_partly_missing_or_infinite_names_its_sample(tmp_path, bad):
    from imubench.io import broad

    p = tmp_path / "t.hdf5"
    data = _broad_file(p)
    q = data["opt_quat"].copy()
    q[17, 2] = bad
    _broad_file(p, opt_quat=q)
    with pytest.raises(ImubenchError, match="sample 17: opt_quat row is partly missing: expected 4 numbers or 4 NaN") as info:
        broad.read(p)
    assert info.value.sample == 17
    (tmp_path / "x.hdf5").write_bytes(b"not an hdf5 file at all")
    with pytest.raises(ImubenchError, match="not a readable HDF5 file"):
        broad.read(tmp_path / "x.hdf5")


TUM = """# a trajectory
# parent_frame: map
# child_frame: cam
# clock: host

1.0 0.1 0.2 0.3 0.0 0.0 0.0 1.0
1.1 0.1 0.2 0.3 0.0 0.0 0.5 0.8660254037844386
# a comment among the poses: parent_frame: ignored
1.2\t0.1 0.2 0.3   0.0 0.0 0.7071067811865476 0.7071067811865476
"""


def test_a_tum_trajectory_reads_xyzw_as_wxyz_with_its_frames_from_the_comments_before_it(tmp_path):
    from imubench.io import tum

    p = tmp_path / "t.tum"
    p.write_text(TUM)
    rec = tum.read(p)
    s = rec.streams["trajectory"]
    np.testing.assert_allclose(s.t_s, [1.0, 1.1, 1.2])
    np.testing.assert_allclose(s.q_wxyz[1], [0.8660254037844386, 0.0, 0.0, 0.5])
    np.testing.assert_allclose(s.q_wxyz[2], [0.7071067811865476, 0.0, 0.0, 0.7071067811865476])
    assert (s.parent, s.child, s.clock, s.source) == ("map", "cam", "host", str(p))
    assert rec.metadata["parent_frame"] == "map" and "findings" not in rec.metadata
    p.write_text("1.0 0 0 0 0 0 0 1\n1.5 0 0 0 0 0 0 1\n")
    plain = tum.read(p).streams["trajectory"]
    assert (plain.parent, plain.child, plain.clock) == ("tum_world", "tum_body", "tum")
    p.write_text("1.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 1 0\n2.0 0 0 0 0 0 0 1.05\n")  # a stamp twice, a loose quaternion
    found = {f["check"]: f["message"] for f in tum.read(p).metadata["findings"]}
    assert set(found) == {"duplicated_stamps", "quaternion_norm"}
    assert tum.sniff("1 2 3 4 5 6 7 8") and not tum.sniff("1,2,3,4,5,6,7,8") and not tum.sniff("1 2 3 4 5 6 7")
    assert not tum.sniff("a 2 3 4 5 6 7 8")


@pytest.mark.parametrize(("text", "message", "line"), [
    ("1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 1\n", "expected 8 values (timestamp tx ty tz qx qy qz qw), got 7", 2),
    ("1.0 0 0 0 0 0 0 1\n1.1 0 0 0 x 0 0 1\n", "qx", 2),
    ("# only comments\n\n", "expected lines of timestamp tx ty tz qx qy qz qw, the file has none", None),
    ("1.0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n", "expected strictly increasing timestamps", 2),
    ("1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 0 0.5\n", "expected a unit quaternion", 2),
])
def test_each_flaw_of_a_tum_file_is_named_with_its_line(tmp_path, text, message, line):
    from imubench.io import tum

    _refused_naming(tum.read, tmp_path / "t.tum", text, message, line)


ATT = """# parent_frame: vicon_world
# child_frame: lframe
# clock: vicon
t_s,qw,qx,qy,qz,movement,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz
0.0,1,0,0,0,1,1e-4,1e-6,2e-6,2e-4,3e-6,3e-4
0.01,,,,,0,1e-4,1e-6,2e-6,2e-4,3e-6,3e-4
0.02,0.8660254037844386,0.5,0,0,0,1e-4,1e-6,2e-6,2e-4,3e-6,3e-4
0.03,0,0,0,1,1,5e-4,0,0,5e-4,0,5e-4
"""


def test_an_attitude_csv_reads_its_gaps_masks_and_stated_covariance(tmp_path):
    from imubench.io import attitude_csv

    p = tmp_path / "a.csv"
    p.write_text(ATT)
    s = attitude_csv.read(p).streams["attitude"]
    np.testing.assert_allclose(s.t_s, [0.0, 0.02, 0.03])
    np.testing.assert_allclose(s.gap_t_s, [0.01])
    assert s.masks["movement"].tolist() == [True, False, True]
    np.testing.assert_allclose(s.cov_rad2[0], [[1e-4, 1e-6, 2e-6], [1e-6, 2e-4, 3e-6], [2e-6, 3e-6, 3e-4]])
    np.testing.assert_allclose(s.cov_rad2[2], np.eye(3) * 5e-4)
    assert (s.parent, s.child, s.clock) == ("vicon_world", "lframe", "vicon")
    p.write_text("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.1,1,0,0,0\n")
    bare = attitude_csv.read(p).streams["attitude"]
    assert (bare.parent, bare.child, bare.clock, bare.cov_rad2) == ("unspecified_parent", "unspecified_child", "", None)


@pytest.mark.parametrize(("edit", "message", "line"), [
    (lambda s: s.replace(",cov_zz", "").replace(",3e-4\n", "\n").replace(",5e-4\n", "\n"), "a covariance has the six columns "
     "cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz: missing cov_zz", 4),
    (lambda s: s.replace("0.02,0.8660254037844386,0.5,0,0,0,", "0.02,0.8660254037844386,0.5,0,0,2,"),
     "column 'movement': extra columns are masks and hold 0 or 1, got 2", 7),
    (lambda s: s.replace("0.03,0,0,0,1,1,5e-4", "0.03,0,0,0,1,1,-5e-4"), "columns cov_xx,cov_yy,cov_zz: a variance is negative (-0.0005 rad^2)", 8),
    (lambda s: s.replace("0.0,1,0,0,0,1", "0.0,,,,,1").replace("0.02,0.8660254037844386,0.5,0,0", "0.02,,,,").replace("0.03,0,0,0,1", "0.03,,,,"),
     "every row is a gap: expected at least one quaternion", None),
    (lambda s: s.replace("0.03,0,0,0,1,", "0.015,0,0,0,1,"), "expected strictly increasing timestamps", 8),
    (lambda s: s.replace("0.03,0,0,0,1,", "0.03,0,0,0,0.5,"), "expected a unit quaternion", 8),
])
def test_each_flaw_of_an_attitude_csv_is_named_with_its_line(tmp_path, edit, message, line):
    from imubench.io import attitude_csv

    _refused_naming(attitude_csv.read, tmp_path / "a.csv", edit(ATT), message, line)


def test_a_raw_imu_csv_reads_its_magnetometer_in_either_unit_and_its_frame(tmp_path):
    from imubench.io import imu_csv

    p = tmp_path / "imu.csv"
    head = "# frame: wb3_sensor\n# clock: wb3\nt_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2"
    rows = ["0.0,0.1,0,0,0,0,9.81", "0.01,0.2,0,0,0,0,9.81", "0.01,9,9,9,0,0,9.81", "0.02,0.3,0,0,0,0,9.81"]
    p.write_text(head + "\n" + "\n".join(rows) + "\n")
    rec = imu_csv.read(p)
    s = rec.streams["imu"]
    np.testing.assert_allclose(s.t_s, [0.0, 0.01, 0.02])  # the stamp given twice: its first row kept
    np.testing.assert_allclose(s.gyr_rad_s[:, 0], [0.1, 0.2, 0.3])
    assert (s.frame, s.clock, s.mag_uT) == ("wb3_sensor", "wb3", None)
    assert rec.metadata["findings"][0]["check"] == "duplicated_stamps"
    mag_rows = [r + ",20,0,-40" for r in (rows[0], rows[1], rows[3])]
    p.write_text(head + ",mag_x_uT,mag_y_uT,mag_z_uT\n" + "\n".join(mag_rows) + "\n")
    assert imu_csv.read(p).streams["imu"].mag_units == "uT"
    p.write_text(head + ",mag_x_au,mag_y_au,mag_z_au\n" + "\n".join(r.replace(",20,0,-40", ",0.4,0,-0.8") for r in mag_rows) + "\n")
    arb = imu_csv.read(p).streams["imu"]
    assert arb.mag_units == "nominal"
    np.testing.assert_allclose(np.linalg.norm(arb.mag_uT, axis=1), 50.0)
    p.write_text(head + ",mag_x_uT,mag_y_uT,mag_z_uT,mag_x_au,mag_y_au,mag_z_au\n" + "\n".join(r + ",1,0,0" for r in mag_rows) + "\n")
    with pytest.raises(ImubenchError, match="expected the magnetometer once, in microtesla .* or arbitrary units .*, not both"):
        imu_csv.read(p)
    p.write_text("t_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n0,0,0,0,0,0,9.81\n0.1,0,0,0,0,0,9.81\n")
    plain = imu_csv.read(p).streams["imu"]
    assert (plain.frame, plain.clock) == ("sensor", "")
    p.write_text("t_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2\n0,0,0,0,0,0,9.81\n0.1,0,0,500,0,0,9.81\n")
    with pytest.raises(ImubenchError, match="deg/s given") as info:
        imu_csv.read(p)
    assert info.value.line == 3


def test_the_recorders_appenders_write_files_their_readers_load_at_every_step(tmp_path):
    """An InertiaCube3 log and a raw IMU CSV appended to while recorded: after each append the file loads with what was
    appended (whole lines, the frames and clock in its comments); an existing file is not overwritten unless asked."""
    from imubench.io import ic3_log, imu_csv

    ic3 = ic3_log.Appender(tmp_path / "a.ic3.csv", clock="host")
    ic3.add([0.0, 0.025], [[10.0, 1.0, -2.0], [11.0, 1.5, -2.5]])
    first = ic3_log.read(tmp_path / "a.ic3.csv").streams["ic3"]
    assert len(first) == 2 and first.clock == "host" and (first.parent, first.child) == (ic3_log.PARENT, ic3_log.CHILD)
    ic3.add(np.array([0.05]), np.array([12.0, 2.0, -3.0]))  # one sample as a flat triple
    ic3.close()
    s = ic3_log.read(tmp_path / "a.ic3.csv").streams["ic3"]
    np.testing.assert_allclose(s.t_s, [0.0, 0.025, 0.05])
    np.testing.assert_allclose(rot.to_euler_zyx(s.q_wxyz, degrees=True)[2], [12.0, 2.0, -3.0], atol=1e-9)
    assert ic3.rows == 3
    with pytest.raises(ImubenchError, match="the table is closed"):
        ic3.add([0.1], [[0.0, 0.0, 0.0]])
    with pytest.raises(ImubenchError, match="the file exists; refusing to overwrite it"):
        ic3_log.Appender(tmp_path / "a.ic3.csv")
    ic3_log.Appender(tmp_path / "a.ic3.csv", overwrite=True).close()  # asked: the file begins again, comments and header alone
    assert (tmp_path / "a.ic3.csv").read_text().splitlines() == ["# parent_frame: " + ic3_log.PARENT, "# child_frame: " + ic3_log.CHILD,
                                                                  "# clock: ic3_host", ",".join(ic3_log.COLUMNS)]

    imu = imu_csv.Appender(tmp_path / "imu.csv", frame="wb3_sensor", clock="wb3")
    imu.add([0.0, 0.01], np.zeros((2, 3)), [[0, 0, 9.81]] * 2, [[20.0, 0, -40.0]] * 2)
    imu.add([0.02], [[0.1, 0, 0]], [[0, 0, 9.81]], [[20.0, 0, -40.0]])
    imu.close()
    r = imu_csv.read(tmp_path / "imu.csv").streams["imu"]
    np.testing.assert_allclose(r.t_s, [0.0, 0.01, 0.02])
    np.testing.assert_allclose(r.gyr_rad_s[2], [0.1, 0, 0])
    assert (r.frame, r.clock, r.mag_units) == ("wb3_sensor", "wb3", "uT")
    plain = imu_csv.Appender(tmp_path / "plain.csv", frame="s", mag=False)
    plain.add([0.0, 0.01], np.zeros((2, 3)), [[0, 0, 9.81]] * 2)
    plain.close()
    p = imu_csv.read(tmp_path / "plain.csv").streams["imu"]
    assert p.mag_uT is None and p.clock == "" and p.frame == "s"


def _c3d_file(path, units="mm", rate=100.0, first_frame=None):
    import ezc3d

    rng = np.random.default_rng(6)
    pos = rng.normal(size=(30, 3, 3)) * 0.2 + [0.0, 0.0, 1.0]
    pos[4, 1] = np.nan
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = ("V0", "V3", "V2")
    c["parameters"]["POINT"]["UNITS"]["value"] = [units]
    pts = np.ones((4, 3, 30))
    pts[:3] = np.transpose(pos, (2, 1, 0)) * {"mm": 1e3, "cm": 1e2, "m": 1.0}.get(units, 1e3)
    c["data"]["points"] = pts
    c.write(str(path))
    return pos


@pytest.mark.parametrize("units", ["mm", "cm", "m"])
def test_a_c3d_file_reads_in_metres_with_its_gaps_rate_and_labels(tmp_path, units):
    from imubench.io import c3d

    p = tmp_path / "t.c3d"
    pos = _c3d_file(p, units=units, rate=250.0)
    rec = c3d.read(p)
    m = rec.streams["markers"]
    assert m.names == ("V0", "V3", "V2") and (m.frame, m.clock) == ("mocap_world", "mocap")
    np.testing.assert_allclose(m.t_s, np.arange(30) / 250.0)
    np.testing.assert_allclose(m.positions_m[~np.isnan(pos)], pos[~np.isnan(pos)], atol=1e-5)  # float32 storage
    assert np.isnan(m.positions_m[4, 1]).all() and rec.metadata == {"rate_hz": 250.0, "first_frame": 0}


@pytest.mark.parametrize(("damage", "message"), [
    (lambda b: b[:1] + b"\x51" + b[2:], "expected a C3D file (byte 2 = 0x50 and at least two 512-byte blocks)"),
    (lambda b: b[:600], "expected a C3D file"),
    (lambda b: b"\x01" + b[1:], "the C3D parameter section (block 1) lies outside the file"),
    (lambda b: b"\xff" + b[1:], "the C3D parameter section (block 255) lies outside the file"),
    (lambda b: b[:512 + 3] + b"\x20" + b[512 + 4:], "unknown C3D processor type 32: expected 84 (Intel), 85 (DEC) or 86 (MIPS)"),
    (lambda b: b[: len(b) - 700], "truncated"),
])
def test_each_flaw_of_a_c3d_header_is_named(tmp_path, damage, message):
    from imubench.io import c3d

    p = tmp_path / "t.c3d"
    _c3d_file(p)
    p.write_bytes(damage(p.read_bytes()))
    with pytest.raises(ImubenchError) as info:
        c3d.read(p)
    assert message in str(info.value) and str(p) in str(info.value)


def test_a_c3d_header_with_its_frames_reversed_or_an_unknown_unit_is_refused(tmp_path):
    import struct

    from imubench.io import c3d

    p = tmp_path / "t.c3d"
    _c3d_file(p)
    raw = bytearray(p.read_bytes())
    first, last = struct.unpack_from("<2H", raw, 6)
    struct.pack_into("<2H", raw, 6, last + 5, first + 5)
    p.write_bytes(bytes(raw))
    with pytest.raises(ImubenchError, match=f"last frame {first + 5} before first frame {last + 5}"):
        c3d.read(p)
    _c3d_file(p, units="in")
    with pytest.raises(ImubenchError, match=r"POINT:UNITS is 'in': expected one of \['cm', 'm', 'mm'\]"):
        c3d.read(p)
    (tmp_path / "none.c3d").write_bytes(b"")
    with pytest.raises(ImubenchError, match="expected a C3D file"):
        c3d.read(tmp_path / "none.c3d")


def test_numeric_rows_parse_as_float_does_and_decline_any_row_that_is_not_numbers():
    from imubench.io.tables import numeric_rows

    rng = np.random.default_rng(9)
    values = rng.normal(size=(300, 4)) * 10.0 ** rng.integers(-8, 8, (300, 4))
    lines = [",".join(repr(float(v)) for v in row) for row in values]
    got = numeric_rows(lines, 4, empty_ok=[False] * 4)
    assert got.view(np.int64).tolist() == values.view(np.int64).tolist()  # correctly rounded: float's bits
    holes = numeric_rows(["1,,3,4", "5,6,,8"], 4, empty_ok=[False, True, True, False])
    assert np.isnan(holes[0, 1]) and np.isnan(holes[1, 2]) and holes[1, 3] == 8.0
    for bad in (["1,2,3"], ["1,2,3,4,5"], ["1,x,3,4"], ['1,"2",3,4'], ["1,2,3,"], ["nan,2,3,4"], ["1,inf,3,4"], ["1,2,3,4", ""],
                ["1,2,3,4\u00e9"], []):
        assert numeric_rows(bad, 4, empty_ok=[False, False, False, False]) is None, bad
    assert numeric_rows(["1,inf,3,4"], 4, empty_ok=[False, True, False, False]) is None  # inf is never a number here
    assert numeric_rows(["1,nan,3,4"], 4, empty_ok=[False, True, False, False]) is not None  # NaN where a gap may be
