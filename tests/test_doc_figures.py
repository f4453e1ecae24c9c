"""The tutorial's (and docs/results.md's) BROAD figures are what imubench computes today (issue 24): each number is read from the
document's own text and compared, to its printed precision, with the result of the command it describes
(BROAD 02 with VQF 9D over `movement`). A change of the code that moves one fails here until the tutorial
says the new figure; a change of the text that no run supports fails too."""


import numpy as np
import pytest
from conftest import BROAD_02, REPO, documented

from imubench.core import rotations as rot
from imubench.io import broad
from imubench.pipeline.evaluation import AlignOptions, calibrate, evaluate
from imubench.pipeline.loading import load_session


@pytest.fixture(scope="module")
def runs():
    def score(method, delay=0.0):
        session = load_session(reference=f"{BROAD_02}#optical", devices=[("imu", f"{BROAD_02}#imu")], raw=True, reference_delay_s=delay)
        return evaluate(session, method=method, estimator="vqf9d", mask="movement").devices["imu"]

    out = {"none": score("none"), "fast": score("fast"), "physics": score("physics"), "physics, delay": score("physics", broad.OPTICAL_DELAY_S)}
    # the rig from 02 on trial 30 (a magnet near the path), on the corrected clock
    rig = calibrate(load_session(reference=f"{BROAD_02}#optical", devices=[("imu", f"{BROAD_02}#imu")], raw=True,
                                 reference_delay_s=broad.OPTICAL_DELAY_S))
    t30 = REPO / "data" / "broad" / "30_disturbed_stationary_magnet_C.hdf5"
    s30 = load_session(reference=f"{t30}#optical", devices=[("imu", f"{t30}#imu")], raw=True, reference_delay_s=broad.OPTICAL_DELAY_S)
    for method, options in (("rig", AlignOptions(rig=rig)), ("none", AlignOptions()), ("physics", AlignOptions())):
        out[f"30 {method}"] = evaluate(s30, method=method, estimator="vqf9d", mask="movement", options=options).devices["imu"]
    return out


def _deg(q) -> float:
    return float(np.degrees(rot.angle(np.asarray(q, float))))


FIGURES = [  # (what, the tutorial's words around the number, the value today)
    ("fast offset ms", r"It finds an offset of (-?[\d.]+) ms", lambda r: r["fast"].alignment.offset_s * 1e3),
    ("fast drift ppm", r"a drift of (-?[\d.]+) ppm", lambda r: r["fast"].alignment.drift_ppm),
    ("fast q_world deg", r"rotations of ([\d.]+) deg \(world", lambda r: _deg(r["fast"].alignment.q_world)),
    ("fast q_body deg", r"and ([\d.]+) deg \(body\) from identity", lambda r: _deg(r["fast"].alignment.q_body)),
    ("none total deg", r"the score drops from ([\d.]+) deg \(`--method none`", lambda r: r["none"].errors.total_rmse_deg),
    ("fast total deg", r"BROAD's own metric\) to ([\d.]+) deg", lambda r: r["fast"].errors.total_rmse_deg),
    ("physics q_world deg", r"it lands ([\d.]+) deg \(q_world\)", lambda r: _deg(r["physics"].alignment.q_world)),
    ("physics q_body deg", r"and ([\d.]+) deg \(q_body\) from the authors' alignment", lambda r: _deg(r["physics"].alignment.q_body)),
    ("physics total deg", r"dataset's ENU\) and scores ([\d.]+) deg", lambda r: r["physics"].errors.total_rmse_deg),
    ("physics mag delay ms", r"lag the gyro's by ([\d.]+) ms", lambda r: r["physics"].alignment.diagnostics["mag_delay_s"] * 1e3),
    ("physics offset ms", r"Its clock offset, (-?[\d.]+) ms", lambda r: r["physics"].alignment.offset_s * 1e3),
    ("corrected offset ms", r"the offset becomes \+?(-?[\d.]+) ms", lambda r: r["physics, delay"].alignment.offset_s * 1e3),
    ("30 rig total deg", r"the rig scores it at ([\d.]+) deg", lambda r: r["30 rig"].errors.total_rmse_deg),
    ("30 dataset total deg", r"\(the dataset's alignment: ([\d.]+)\)", lambda r: r["30 none"].errors.total_rmse_deg),
    ("30 physics total deg", r"instead of scoring ([\d.]+) deg", lambda r: r["30 physics"].errors.total_rmse_deg),
]


def test_the_tutorials_trial_30_statuses_are_todays(runs):
    assert runs["30 rig"].status == "ok" and any(f.startswith("field_disturbed") for f in runs["30 rig"].alignment.flags)
    failed = runs["30 physics"].alignment.failure
    assert runs["30 physics"].status != "ok" and {"frames_disagree", "field_disturbed"} <= {f.split(":")[0] for f in failed}


RESULTS_FIGURES = [  # the same runs, as docs/results.md's table of what works quotes them
    ("fast offset ms", r"on BROAD the fast method finds ([\d.]+) ms and [\d.]+ deg", lambda r: abs(r["fast"].alignment.offset_s) * 1e3),
    ("fast q_world deg", r"on BROAD the fast method finds [\d.]+ ms and ([\d.]+) deg", lambda r: _deg(r["fast"].alignment.q_world)),
]


@pytest.mark.parametrize(("doc", "what", "pattern", "value"), [("docs/tutorial.md", *f) for f in FIGURES] + [("docs/results.md", *f) for f in RESULTS_FIGURES],
                         ids=[f"tutorial: {f[0]}" for f in FIGURES] + [f"results: {f[0]}" for f in RESULTS_FIGURES])
def test_the_documents_broad_figure_is_todays(runs, doc, what, pattern, value):
    quoted, half_digit = documented(doc, pattern)
    got = value(runs)
    assert abs(got - quoted) <= half_digit + 1e-9, f"{what}: {doc} says {quoted}, imubench computes {got:.4f}"
