"""A magnetometer in arbitrary units (RepoIMU's is normalised to about 1): declared in the file, the manifest or
with --mag-units, it is used by its direction only, and a real recording scores as it does in microtesla."""

import json

import numpy as np
import pytest
from conftest import BROAD_02, documented

from imubench.cli.main import main
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.series import NOMINAL_FIELD_UT, ImuSeries, magnetometer_units
from imubench.io import imu_csv
from imubench.io.manifest import write_manifest
from imubench.pipeline.evaluation import evaluate
from imubench.pipeline.loading import load_imu, load_session


@pytest.fixture(scope="module")
def normalised(tmp_path_factory):
    """BROAD 02's IMU with its magnetometer normalised to 1 per sample (as RepoIMU ships it), as a raw IMU CSV in
    arbitrary units (mag_*_au) and with the microtesla column names."""
    folder = tmp_path_factory.mktemp("au")
    imu, _ = load_imu(f"{BROAD_02}#imu")
    unit = imu.mag_uT / np.linalg.norm(imu.mag_uT, axis=1, keepdims=True)
    rows = np.column_stack([imu.t_s, imu.gyr_rad_s, imu.acc_m_s2, unit])
    for name, mag in (("au.csv", imu_csv.MAG_AU), ("as_ut.csv", imu_csv.MAG)):
        np.savetxt(folder / name, rows, fmt="%.17g", delimiter=",", comments="", header=",".join((*imu_csv.COLUMNS, *mag)))
    return folder, imu, unit


def test_the_direction_is_kept_and_the_scale_is_nominal(normalised):
    folder, imu, unit = normalised
    read = imu_csv.read(folder / "au.csv").streams["imu"]
    assert read.mag_units == "nominal"
    np.testing.assert_allclose(read.mag_uT / np.linalg.norm(read.mag_uT, axis=1, keepdims=True), unit, atol=1e-9)
    assert np.median(np.linalg.norm(read.mag_uT, axis=1)) == pytest.approx(NOMINAL_FIELD_UT, rel=1e-9)
    assert read.window(100, 900).mag_units == "nominal"  # a window keeps its scale (not scaled again)
    np.testing.assert_array_equal(read.window(100, 900).mag_uT, read.mag_uT[100:900])
    imu_csv.write(read, folder / "again.csv")  # written back, it says so, and reads the same
    assert any(line.startswith("t_s,") and "mag_x_au" in line for line in (folder / "again.csv").read_text().splitlines()[:5])
    np.testing.assert_allclose(imu_csv.read(folder / "again.csv").streams["imu"].mag_uT, read.mag_uT, rtol=1e-12)
    with magnetometer_units("arbitrary"):
        assert ImuSeries(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2, unit).mag_units == "nominal"
    with pytest.raises(ImubenchError, match="declare its mag_units arbitrary") as info:  # undeclared, it is refused, and says how to declare it
        imu_csv.read(folder / "as_ut.csv")
    assert info.value.option == "mag_units"  # the command line names its flag (--mag-units)


def test_a_normalised_magnetometer_scores_as_the_microtesla_one(normalised, tmp_path):
    folder, imu, _ = normalised
    reference = f"{BROAD_02}#optical"
    for method in ("none", "physics"):  # the dataset's alignment; physics, which needs the field's direction only
        results = {}
        for label, spec, units in (("uT", f"{BROAD_02}#imu", None), ("au", str(folder / "au.csv"), None),
                                   ("declared", str(folder / "as_ut.csv"), "arbitrary")):
            session = load_session(reference=reference, devices=[("imu", spec)], raw=True, reference_delay_s=1 / 240, mag_units=units)
            results[label] = evaluate(session, method=method, estimator="vqf9d", mask="movement")
        base = results["uT"].devices["imu"]
        assert base.status == "ok"
        for label in ("au", "declared"):
            dev = results[label].devices["imu"]
            assert dev.status == "ok", dev.alignment.failure
            assert any(f.check == "magnitude" and "arbitrary units" in f.message for f in results[label].health)
            if method == "none":  # VQF reads the field's direction only: the same attitude, the same score
                assert dev.errors.total_rmse_deg == pytest.approx(base.errors.total_rmse_deg, abs=1e-6), label
            else:  # north from unit vectors (a hard iron no longer a constant offset) within the stated 1-sigma of the uT one
                world = float(np.degrees(rot.angle_between(dev.alignment.q_world, base.alignment.q_world)))
                assert world < dev.alignment.uncertainty["world_deg"], (label, world)
                for pattern, value in ((r"physics puts north ([\d.]+) deg from the microtesla", world),
                                       (r"recording's \(stated 1-sigma ([\d.]+);", dev.alignment.uncertainty["world_deg"])):
                    quoted, half_digit = documented("docs/formats.md", pattern)  # what the format's documentation says
                    assert abs(value - quoted) <= half_digit, (label, pattern, value)
                assert abs(dev.errors.total_rmse_deg - base.errors.total_rmse_deg) < 0.3  # measured 1.00 against 1.21
    # a manifest declares it for a folder; --mag-units for files named one by one
    write_manifest(folder, reference, {"imu": ("as_ut.csv", "raw-imu")}, overwrite=True)
    doc = json.loads((folder / "manifest.json").read_text())
    doc["devices"]["imu"]["mag_units"] = "arbitrary"
    (folder / "manifest.json").write_text(json.dumps(doc))
    assert main(["-q", "score", str(folder), "--allow-outside", "--reference-delay", "broad", "--filter", "vqf9d", "--method", "physics",
                 "--mask", "movement", "--json", str(tmp_path / "m.json")]) == 0
    assert json.loads((tmp_path / "m.json").read_text())["devices"]["imu"]["status"] == "ok"
    assert main(["-q", "estimate", str(folder / "as_ut.csv"), "--filter", "wb3", "--mag-units", "arbitrary", "--out", str(tmp_path / "e.csv")]) == 0
    doc["devices"]["imu"]["mag_units"] = "gauss"
    (folder / "manifest.json").write_text(json.dumps(doc))
    with pytest.raises(ImubenchError, match="mag_units: expected one of uT, arbitrary"):
        load_session(folder, raw=True, allow_outside=True)
