"""bench/same_outputs.py's comparison: numbers equal to their stated tolerance, words and printed figures exact."""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
import same_outputs as so  # noqa: E402


def _doc(total=1.234567, offset=0.0123456789, drift=1.5, q=(1.0, 0.0, 0.0, 0.0), status="ok"):
    return {"devices": {"wb3": {"total_rmse_deg": total, "status": status, "alignment": {
        "offset_s": offset, "drift_ppm": drift, "q_body": list(q), "n_pairs": 5000}}}}


def _turned(angle_deg: float) -> tuple[float, ...]:
    base = Rotation.from_rotvec([0.3, -0.2, 0.1])
    q = (Rotation.from_rotvec(np.radians(angle_deg) * np.array([0.0, 0.6, 0.8])) * base).as_quat(scalar_first=True)
    return tuple(float(x) for x in q)


@pytest.mark.parametrize(("key", "kind", "tol"), [
    ("total_rmse_deg", "degrees", 1e-6), ("offset_s", "seconds", 1e-9), ("t_s", "seconds", 1e-9), ("drift_ppm", "ppm", 1e-6),
    ("offset_ms", "milliseconds", 1e-6), ("q_body", "quaternion, deg of rotation", 1e-7), ("qx", "quaternion component", 1e-9),
    ("nees", "relative", 1e-9), ("n_pairs", "relative", 1e-9),
])
def test_each_key_gets_the_tolerance_of_its_unit(key, kind, tol):
    assert so.tolerance_of(key) == (kind, tol)


@pytest.mark.parametrize(("change", "same"), [
    ({"total": 1.234567 + 5e-7}, True), ({"total": 1.234567 + 2e-6}, False),
    ({"offset": 0.0123456789 + 5e-10}, True), ({"offset": 0.0123456789 + 2e-9}, False),
    ({"drift": 1.5 + 5e-7}, True), ({"drift": 1.5 + 2e-6}, False),
    ({"status": "failed"}, False),
])
def test_a_number_within_its_tolerance_is_the_same_and_one_past_it_is_named(change, same):
    numbers = so.Numbers()
    assert so.compare_numbers(_doc(), _doc(**change), numbers, "score.json") is same
    if not same:
        assert numbers.first_past.startswith("score.json/devices/wb3/")
        assert ("alignment" in numbers.first_past) is (set(change) <= {"offset", "drift"})


@pytest.mark.parametrize(("angle_deg", "same"), [(5e-8, True), (3e-7, False)])
def test_a_quaternion_is_held_by_its_angle_not_its_components(angle_deg, same):
    numbers = so.Numbers()
    base = _turned(0.0)
    assert so.compare_numbers(_doc(q=base), _doc(q=_turned(angle_deg)), numbers) is same
    assert numbers.largest["quaternion, deg of rotation"] == pytest.approx(angle_deg, rel=1e-3, abs=2e-9)
    # q and -q are one rotation
    assert so.compare_numbers(_doc(q=base), _doc(q=tuple(-x for x in base)), so.Numbers())


def test_keys_lists_and_nan_are_compared_exactly():
    assert not so.compare_numbers({"a": 1.0}, {"b": 1.0}, so.Numbers())
    assert not so.compare_numbers({"a": [1.0, 2.0]}, {"a": [1.0]}, so.Numbers())
    assert so.compare_numbers({"a_deg": math.nan}, {"a_deg": math.nan}, so.Numbers())
    assert not so.compare_numbers({"a_deg": math.nan}, {"a_deg": 0.0}, so.Numbers())
    assert not so.compare_numbers({"flag": True}, {"flag": False}, so.Numbers())


def _run_folder(root: Path, doc: dict, csv: str, stdout: str) -> Path:
    root.mkdir()
    (root / "score.json").write_text(json.dumps(doc))
    (root / "samples.csv").write_text(csv)
    files = {n: hashlib.sha256((root / n).read_bytes()).hexdigest() for n in ("score.json", "samples.csv")}
    (root / "_files.json").write_text(json.dumps(files))
    (root / "_commands.json").write_text(json.dumps({"block :: imubench score": {"rc": 0, "stdout": stdout}}))
    return root


CSV = "t_s,qw,qx,qy,qz,total_err_deg\n0.0,1.0,0.0,0.0,0.0,1.25\n0.01,0.9999,0.01,0.0,0.0,1.5\n"


def test_two_runs_within_their_tolerances_compare_the_same_and_a_moved_figure_does_not(tmp_path):
    a = _run_folder(tmp_path / "a", _doc(), CSV, "total 1.23 deg\n")
    b = _run_folder(tmp_path / "b", _doc(total=1.234567 + 3e-7), CSV.replace("1.25", "1.2500004"), "total 1.23 deg\n")
    assert so.compare(a, b, None) == 0
    c = _run_folder(tmp_path / "c", _doc(), CSV.replace("1.25", "1.26"), "total 1.23 deg\n")
    assert so.compare(a, c, None) == 1
    d = _run_folder(tmp_path / "d", _doc(), CSV, "total 1.24 deg\n")  # a printed figure moved: never within a tolerance
    assert so.compare(a, d, None) == 1


def test_the_report_names_the_first_number_past_its_tolerance(tmp_path, capsys):
    a = _run_folder(tmp_path / "a", _doc(), CSV, "x\n")
    b = _run_folder(tmp_path / "b", _doc(), CSV.replace("1.25", "1.2501"), "x\n")
    assert so.compare(a, b, None) == 1
    out = capsys.readouterr().out
    assert "samples.csv, column total_err_deg, row 0: 1.25 against 1.2501 (degrees, tolerance 1e-06)" in out
    assert "degrees 0.0001 (1e-06)" in out


def test_commands_are_matched_by_their_words_not_their_block_number():
    """A block added above renumbers the blocks after it: the same command in the same document is the same command; one
    run twice is matched in order."""
    a = so._by_command({"README.md#6 :: imubench estimate x": {"rc": 0}, "README.md#8 :: imubench score y": {"rc": 0},
                        "README.md#9 :: imubench score y": {"rc": 3}})
    b = so._by_command({"README.md#7 :: imubench estimate x": {"rc": 0}, "README.md#9 :: imubench score y": {"rc": 0},
                        "README.md#10 :: imubench score y": {"rc": 3}})
    assert a == b and a["README.md :: imubench score y (2)"] == {"rc": 3}
    assert so._by_command({"docs/tutorial.md#1 :: imubench score y": {}}) != so._by_command({"README.md#1 :: imubench score y": {}})
