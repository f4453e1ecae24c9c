"""A package extends imubench without editing it (issue 23): examples/plugin registers a format, an alignment
method, a data-health check and an estimator, one entry point each; installed (here into a folder of its
own), ``imubench score`` uses all four in one run, and without it none of them exists."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO

from imubench import io
from imubench.core import rotations as rot
from imubench.core.series import AttitudeSeries

BROAD = REPO / "data" / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
Q_WORLD = rot.from_rotvec(np.array([[0.1, -0.2, 0.3]]))[0]


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    """examples/plugin installed with pip into a folder of its own (not into the test environment), built from a copy:
    the build's files stay out of the repository, and tests run side by side (``-n auto``) never build in one folder."""
    source, target = tmp_path_factory.mktemp("plugin-source") / "plugin", tmp_path_factory.mktemp("plugin")
    shutil.copytree(REPO / "examples" / "plugin", source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--target", str(target),
                    str(source)], check=True, capture_output=True, text=True)
    return target


def _run(plugin, *code_or_args, python=False, cwd=None):
    env = {**os.environ, "PYTHONPATH": str(plugin)}
    argv = [sys.executable, "-c", code_or_args[0]] if python else [sys.executable, "-m", "imubench", *code_or_args]
    return subprocess.run(argv, capture_output=True, text=True, env=env, cwd=cwd)


def test_the_plugins_four_entries_are_used_by_one_score(plugin, tmp_path):
    # the device: the reference seen from another world frame, written in the plugin's format by io.write
    ref = io.read(BROAD).pick(AttitudeSeries, "optical")
    dev = tmp_path / "dev.qtsv"
    np.save(tmp_path / "q.npy", rot.multiply(np.repeat(Q_WORLD[None], len(ref), 0), ref.q_wxyz))
    np.save(tmp_path / "t.npy", ref.t_s)
    wrote = _run(plugin, "import numpy as np, sys; from imubench import io; from imubench.core.series import AttitudeSeries; "
                 f"d = sys.argv; s = AttitudeSeries(np.load({str(tmp_path / 't.npy')!r}), np.load({str(tmp_path / 'q.npy')!r}), 'world', 'body'); "
                 f"print(io.write(s, {str(dev)!r}).name)", python=True)
    assert wrote.returncode == 0 and wrote.stdout.strip() == "quat-tsv", wrote.stderr
    out = tmp_path / "score.json"
    r = _run(plugin, "score", "--reference", f"{BROAD}#optical", "--device", f"dev={dev}", "--device", f"imu={BROAD}#imu",
             "--filter", "gyro-only", "--method", "mean-world", "--json", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["align"] == "mean-world" and doc["provenance"]["estimator"]["name"] == "gyro-only"
    got = doc["devices"]["dev"]
    # the format read it back and the method recovered q_world: the device's attitude is the reference's
    assert got["status"] == "ok" and got["total_rmse_deg"] < 1e-6
    # q_dev = Q q_ref, so q_world (q_refworld_devearth) is Q*
    assert np.degrees(rot.angle_between(np.array(got["alignment"]["q_world_wxyz"]), rot.conjugate(Q_WORLD))) < 1e-6
    # the estimator ran: a gyro integrated alone drifts away from the reference (several degrees over 3 minutes)
    assert 2.0 < doc["devices"]["imu"]["total_rmse_deg"] < 60.0
    # the check looked at the reference: BROAD's trials start and end at rest
    rests = [f for f in doc["data_health"] if f["check"] == "long_rest"]
    assert len(rests) == 1 and rests[0]["stream"] == "reference" and rests[0]["spans_s"][0][0] < 10.0


def test_without_the_plugin_its_entries_do_not_exist(plugin, tmp_path):
    r = subprocess.run([sys.executable, "-m", "imubench", "score", "--reference", f"{BROAD}#optical", "--device", f"imu={BROAD}#imu",
                        "--filter", "vqf9d", "--method", "mean-world"], capture_output=True, text=True)
    assert r.returncode == 2 and "invalid choice: 'mean-world'" in r.stderr
    listed = _run(plugin, "from imubench import estimators, health, io; from imubench.sync.methods import METHODS; "
                  "print(sorted(set(estimators.available()) & {'gyro-only'}), 'quat-tsv' in io.FORMATS, 'mean-world' in METHODS, "
                  "'long_rest' in health.CHECKS)", python=True)
    assert listed.stdout.split() == ["['gyro-only']", "True", "True", "True"], listed.stderr
    from imubench import estimators, health
    from imubench.sync.methods import METHODS

    assert "gyro-only" not in estimators.available() and "quat-tsv" not in io.FORMATS
    assert "mean-world" not in METHODS and "long_rest" not in health.CHECKS


def test_a_plugin_that_takes_a_built_in_name_is_refused(tmp_path):
    """An entry point that repeats a built-in name is an error naming both, never a silent replacement."""
    dist = tmp_path / "clash-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: clash\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[imubench.methods]\nfast = clash:METHOD\n")
    r = subprocess.run([sys.executable, "-c", "from imubench.sync.methods import METHODS; list(METHODS)"], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert r.returncode != 0 and "registers the alignment method 'fast'" in r.stderr and "imubench.sync.fast:METHOD" in r.stderr


def test_a_file_two_formats_claim_is_an_error_naming_both(tmp_path, monkeypatch):
    """Detection asks every format, in no order that matters: a second format that takes the same files is refused."""
    import dataclasses

    from imubench.core.errors import ImubenchError

    path = tmp_path / "a.csv"
    path.write_text("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,0,0\n0.02,1,0,0,0\n")
    assert io.detect(path).name == "attitude-csv"
    twin = dataclasses.replace(io.FORMATS["attitude-csv"], name="attitude-twin")
    io.FORMATS.add("attitude-twin", twin)
    try:
        with pytest.raises(ImubenchError, match=r"\['attitude-csv', 'attitude-twin'\] each take this file") as err:
            io.detect(path)
        assert "a.csv" in str(err.value)
    finally:
        io.FORMATS.remove("attitude-twin")
    assert io.detect(path).name == "attitude-csv"


def test_an_entry_of_the_wrong_kind_is_refused():
    """Each registry takes only its own kind of entry, under its own name."""
    from imubench.core.errors import ImubenchError
    from imubench.sync.methods import METHODS, AlignMethod

    with pytest.raises(ImubenchError, match="must be a AlignMethod whose name is 'odd'"):
        METHODS.add("odd", lambda request: None)
    with pytest.raises(ImubenchError, match="whose name is 'odd'"):
        METHODS.add("odd", AlignMethod("even", "named otherwise", None))
    assert "odd" not in METHODS
