"""The documents' figures, written from the result files (bench/results/*.json): what the README and docs/*.md show
in their ``[[[cog ]]]`` blocks (cogapp renders them: ``cog -r -I bench README.md docs/*.md``; ``tests/test_rendered_docs.py``
holds that rendering again changes nothing). A figure no result file holds is not written.

Each function returns the Markdown of one passage; it reads only the result files, never runs a benchmark. The
thresholds it names are read from the code's settings (:class:`PhysicsSettings`, :class:`Acceptance`) and the ``tilted``
trial's tilt from its trial file, not written again.
"""

from __future__ import annotations

import json
import math
import re
from decimal import ROUND_HALF_UP, Decimal
from functools import cache
from pathlib import Path

from imubench.sim.trial import load_trial
from imubench.sync.alignment import Acceptance
from imubench.sync.physics import PhysicsSettings

RESULTS = Path(__file__).resolve().parent / "results"


@cache
def result(name: str) -> dict:
    """The result file ``bench/results/<name>.json``."""
    return json.loads((RESULTS / f"{name}.json").read_text())


def _signed(values) -> str:
    return f"{min(values):+.2f} to {max(values):+.2f}"


def _short(reasons: str) -> str:
    return ", ".join(f"`{r.strip()}`" for r in reasons.split(",") if r.strip()) if reasons else ""


# --- real_validity: BROAD, every method against the dataset's own alignment -----------------------------------------


def _broad_rows(method: str, status: str | None = None) -> list[dict]:
    return [r for r in result("real_validity")["rows"] if r["method"] == method and (status is None or r["status"] == status)]


def _trials() -> list[str]:
    return sorted({r["trial"][:2] for r in result("real_validity")["rows"]})


def _failed_by_trial(method: str) -> str:
    """Per trial where ``method`` failed: its reasons (VQF 9D's run, or the first that failed)."""
    out = {}
    for r in _broad_rows(method):
        if r["status"] != "ok" and r["trial"][:2] not in out:
            out[r["trial"][:2]] = _short(r.get("failure", ""))
    return "; ".join(f"{t}: {why}" for t, why in out.items())


def _silent(method: str, limit_deg: float = 1.0) -> int:
    return sum(abs(r["vs_dataset_deg"]) > limit_deg for r in _broad_rows(method, "ok"))


HEADER = "| figure | value | command |\n| --- | --- | --- |"


def validity_table() -> str:
    """docs/results.md's table of what the real-data validity and the failure modes measure."""
    return "\n".join([HEADER, real_validity_row(), failure_modes_row()])


def real_validity_row() -> str:
    """The README's row of the real-data validity."""
    phys, rig = _broad_rows("physics"), _broad_rows("rig")
    phys_ok, rig_ok = _broad_rows("physics", "ok"), _broad_rows("rig", "ok")
    trials = ", ".join(_trials())
    worst = max(abs(r["vs_dataset_deg"]) for r in phys_ok)
    return (f"| real-data validity: BROAD {trials} x VQF 9D, WB-3 EKF x none, physics, rig, fast (clock corrected by 1/240 s) | "
            f"physics: {len(phys_ok)} of {len(phys)} pass, within {worst:.2f} deg of the dataset's score; the rest fail naming why "
            f"({_failed_by_trial('physics')}); rig (from 02, or 07 for 02): {len(rig_ok)} of {len(rig)} pass, {_signed([r['vs_dataset_deg'] for r in rig_ok])} "
            f"deg from the dataset's score, the rest fail where the rig's own 1-sigma would move the score by more than the tolerance "
            f"(`alignment_uncertain`); runs silently (status ok) more than 1 deg off: {_silent('physics')} physics, {_silent('rig')} rig | "
            f"`python bench/real_validity.py` ({_seconds('real_validity')} s) |")


def _seconds(name: str) -> int:
    return int(round(result(name)["seconds"])) if "seconds" in result(name) else 0


def real_validity_paragraph() -> str:
    """docs/results.md's passage on BROAD."""
    phys, rig = _broad_rows("physics"), _broad_rows("rig")
    phys_ok, rig_ok = _broad_rows("physics", "ok"), _broad_rows("rig", "ok")
    cov = result("real_validity")["coverage"]
    passed = sorted({r["trial"][:2] for r in phys_ok})
    sigmas = [r["score_sigma_deg"] for r in phys_ok + rig_ok if r.get("score_sigma_deg") is not None]

    def covered(key: str) -> str:
        c = cov[key]
        return f"{c['covered']} of {c['runs']} within 1-sigma, {c.get('covered_2', '-')} within 2"

    return (f"On real data (`python bench/real_validity.py`, [bench/results/real_validity.md](../bench/results/real_validity.md)), the "
            f"{len(_trials())} shipped BROAD trials ({', '.join(_trials())}), VQF 9D and the WB-3 EKF, every method, on the corrected clock: "
            f"physics passes {len(phys_ok)} of {len(phys)} runs (trials {', '.join(passed)}), within "
            f"{max(abs(r['vs_dataset_deg']) for r in phys_ok):.2f} deg of the dataset's score, and fails the rest naming why "
            f"({_failed_by_trial('physics')}). The rig (calibrated on 02, or on 07 for 02) passes {len(rig_ok)} of {len(rig)}, "
            f"{_signed([r['vs_dataset_deg'] for r in rig_ok])} deg from the dataset's score; it fails where its own 1-sigma, carried through "
            f"the score, would move the total by more than the tolerance ({_failed_by_trial('rig')}). No run is silently (status ok) more "
            f"than 1 deg off ({_silent('physics')} physics, {_silent('rig')} rig). Where a score passed, its 1-sigma from the alignment is "
            f"{min(sigmas):.2f}-{max(sigmas):.2f} deg. Against the dataset's own alignment the stated 1-sigmas hold: physics' offset "
            f"{covered('physics.offset')}, north {covered('physics.north')}, vertical {covered('physics.tilt')}, q_body {covered('physics.body')}; "
            f"the rig's offset {covered('rig.offset')}, north {covered('rig.north')}, vertical {covered('rig.tilt')}, q_body {covered('rig.body')} "
            "(too few runs to tell a coverage of 95 % from one of 100 %).")


# --- failure_modes: the virtual lab's failure-mode trials --------------------------------------------------------------


def _lab_rows(method: str | None = None, trial: str | None = None) -> list[dict]:
    return [r for r in result("failure_modes")["rows"] if (method is None or r["method"] == method) and (trial is None or r["trial"] == trial)]


def _lab_failed(trial: str, method: str = "physics") -> str:
    rows = _lab_rows(method, trial)
    failed = [r for r in rows if r["status"] != "ok"]
    reasons = sorted({x for r in failed for x in r["failure"]})
    return f"{len(failed)} of {len(rows)}" + (f" ({', '.join(f'`{x}`' for x in reasons)})" if reasons else "")


def _coverage(method: str, param: str) -> tuple[int, int, int]:
    pairs = [r["error"][param] for r in _lab_rows(method) if r["status"] == "ok" and "error" in r
             and math.isfinite(r["error"][param][1]) and math.isfinite(r["error"][param][0])]
    return sum(e <= s for e, s in pairs), sum(e <= 2 * s for e, s in pairs), len(pairs)


def _tilted_deg() -> float:
    """How far the ``tilted`` trial's Vicon world is off level, degrees: its +z turned about x, then y (cos = cos a cos b)."""
    a, b = (math.radians(v) for v in load_trial("tilted").config["vicon"]["tilt_deg"])
    return math.degrees(math.acos(math.cos(a) * math.cos(b)))


def failure_modes_row() -> str:
    """The README's row of the virtual lab's failure modes."""
    doc = result("failure_modes")
    trials = sorted({r["trial"] for r in doc["rows"]} - {"B"}, key=[r["trial"] for r in doc["rows"]].index)
    silent = sum(r["status"] == "ok" and abs(r["vs_truth_deg"]) > 1.0 for r in doc["rows"])
    same = [r["vs_truth_deg"] for r in _lab_rows("rig") if r["trial"] != "tilted" and r["status"] == "ok"]
    cov = {p: _coverage("physics", p) for p in ("offset", "body", "north", "tilt")}
    return (f"| the virtual lab's failure-mode trials ({', '.join(trials)}), {doc['seeds']} seeds, VQF 9D and the WB-3 EKF | physics fails "
            f"loudly on every {', '.join(t for t in trials if all(r['status'] != 'ok' for r in _lab_rows('physics', t)))} run; "
            f"{silent} of {len(doc['rows'])} runs silently over 1 deg; the rig from trial B {_signed(same)} deg from the truth in its own "
            f"room, and {_signed([r['vs_truth_deg'] for r in _lab_rows('rig', 'tilted')])} in a room whose Vicon world is {_tilted_deg():.1f} deg off level "
            f"(the recording's own vertical disagrees, flagged `rig_disagrees`; {_lab_failed('tilted', 'rig')} failed where it moves the score past the tolerance); "
            "physics' stated 1-sigmas hold the truth within 2 of them: "
            + ", ".join(f"{p} {c[1]} of {c[2]}" for p, c in cov.items()) + f" | `python bench/failure_modes.py --seeds {doc['seeds']}` |")


def failure_modes_paragraph() -> str:
    """docs/results.md's passage on the virtual lab's failure modes."""
    doc = result("failure_modes")
    silent = sum(r["status"] == "ok" and abs(r["vs_truth_deg"]) > 1.0 for r in doc["rows"])
    lines = [f"In the virtual lab, `python bench/failure_modes.py --seeds {doc['seeds']}` "
             "([bench/results/failure_modes.md](../bench/results/failure_modes.md)) runs the failure-mode trials with physics and "
             f"with a rig calibrated on trial B of the same seed: {silent} of {len(doc['rows'])} runs are silently more than 1 deg off. "
             "Physics fails "
             + "; ".join(f"`{t}` {_lab_failed(t)}" for t in ("lowrot", "translation", "magnet", "iron", "gapfill") if _lab_rows("physics", t))
             + f", and passes `tilted` (the Vicon world {_tilted_deg():.1f} deg off level) {_signed([r['vs_truth_deg'] for r in _lab_rows('physics', 'tilted')])} "
             "deg from the truth, measuring the vertical. How often the stated 1-sigmas hold the truth (within 1 and within 2 of them; "
             "nominal 68 and 95 %):", ""]
    for method in ("physics", "rig"):
        cells = []
        for param in ("offset", "body", "north", "tilt"):
            one, two, n = _coverage(method, param)
            cells.append(f"{param} {one / n:.0%} / {two / n:.0%} of {n}" if n else f"{param} -")
        lines.append(f"- {method}: " + ", ".join(cells))
    return "\n".join(lines)


def _physics_of(trial: str, name: str = "vqf9d") -> dict:
    return next(r for r in _broad_rows("physics") if r["trial"].startswith(trial) and r["filter"] == name)


def broad_physics_paragraph() -> str:
    """docs/sync.md's passage on physics and the rig on BROAD."""
    passed = sorted({r["trial"][:2] for r in _broad_rows("physics", "ok")})
    ps = {t: _physics_of(t) for t in passed}
    ekf = {t: _physics_of(t, "wb3") for t in passed}
    none = {(r["trial"][:2], r["filter"]): r["total_rmse_deg"] for r in _broad_rows("none")}
    rig_ok = _broad_rows("rig", "ok")

    def each(rows: dict, key: str, spec: str, field: bool = False) -> str:
        return " / ".join(format((rows[t]["field"] if field else rows[t])[key], spec) for t in passed)

    def claimed(name: str) -> str:
        return " / ".join(format(none[t, name], ".2f") for t in passed)

    return (f"On real data, the {len(_trials())} BROAD trials in data/broad (OptiTrack reference, synchronised and aligned by the dataset's "
            "authors; `python bench/real_validity.py`, [bench/results/real_validity.md](../bench/results/real_validity.md)), every run on the "
            f"corrected clock (below): on the undisturbed rotation trials {' / '.join(passed)}, physics from the raw IMU puts north "
            f"{each(ps, 'north_deg', '+.2f')} deg from the dataset's (1-sigma {each(ps, 'north_sigma_deg', '.2f')}), its vertical "
            f"{each(ps, 'tilt_deg', '.2f')} deg from the dataset's +z (1-sigma {each(ps, 'tilt_sigma_deg', '.2f')}) and q_body "
            f"{each(ps, 'body_deg', '.2f')} deg from the dataset's; it measures magnetic north at {each(ps, 'heading_deg', '.1f', True)} deg (the "
            f"dataset's ENU puts it at 90), a dip of {each(ps, 'dip_deg', '.1f', True)} deg and {each(ps, 'strength_uT', '.1f', True)} uT. Total "
            f"RMSE with physics: VQF 9D {each(ps, 'total_rmse_deg', '.2f')} deg against the dataset's alignment's {claimed('vqf9d')}; the WB-3 EKF "
            f"{each(ekf, 'total_rmse_deg', '.2f')} against {claimed('wb3')}; the score's 1-sigma from the alignment {each(ps, 'score_sigma_deg', '.2f')} "
            f"deg (VQF 9D). On {', '.join(t for t in _trials() if t not in passed)} physics fails, naming why (next section); the rig passes "
            f"{len(rig_ok)} of {len(_broad_rows('rig'))} runs, {_signed([r['vs_dataset_deg'] for r in rig_ok])} deg from the dataset's score, and "
            "fails the others where its own 1-sigma, carried through the score, moves it by more than the tolerance.")


def reasons_table() -> str:
    """docs/sync.md's table of what physics checks, with BROAD's and the virtual lab's figures."""
    rows = {r["trial"][:2]: r["field"] for r in _broad_rows("physics") if r["filter"] == "vqf9d"}
    lab = {t: [r["checks"] for r in _lab_rows("physics", t) if r["filter"] == "vqf9d"] for t in ("B", "magnet", "iron", "lowrot", "translation")}

    def median(trial: str, key: str) -> float:
        values = sorted(c[key] for c in lab[trial] if c.get(key) is not None)
        return values[len(values) // 2] if values else math.nan

    def each(key: str, digits: int = 1, trials=None) -> str:
        trials = trials or list(rows)
        return " / ".join(trials) + ": " + " / ".join("-" if rows[t][key] is None else f"{rows[t][key]:.{digits}f}" for t in trials)

    s, accept = PhysicsSettings(), Acceptance()
    north = [t for t in rows if rows[t]["north_sigma_deg"] > s.max_north_deg]
    frames = [t for t in rows if rows[t]["frames_deg"] is not None and rows[t]["frames_allowed_deg"] is not None
              and rows[t]["frames_deg"] > rows[t]["frames_allowed_deg"]]
    return "\n".join([
        "| reason | what the data show | BROAD | virtual lab (median of the seeds) |",
        "| --- | --- | --- | --- |",
        f"| `frames_disagree` | the gyro's and the magnetometer's frames (two measurements of q_body) differ by more than {s.frame_agreement_sigmas:g} x their combined "
        "1-sigma; never averaged then | " + "; ".join(f"{t}: {rows[t]['frames_deg']:.1f} deg (allowed {rows[t]['frames_allowed_deg']:.1f})" for t in frames)
        + f" | `magnet`: {median('magnet', 'frames_deg'):.1f} deg (allowed {median('magnet', 'allowed_deg'):.1f}) |",
        f"| `field_disturbed` | the field's heading in the reference world, smoothed over {s.field_smooth_s:g} s, repeats a variation of more than "
        f"{s.max_room_field_deg:g} deg RMS where the device returns within {s.revisit_radius_m * 100:g} cm of where it was ({s.room_field_sigmas:g} sigma above what "
        "the magnetometer's noise and the motion give, which do not repeat with the place); or, whatever repeats, its variation over time or "
        f"with position over {s.max_field_heading_deg:g} deg (95th percentile) | " + each("room_fixed_deg", 2) + " deg RMS (95th percentile "
        + each("heading_variation_deg").split(": ")[1] + f") | `magnet`: {median('magnet', 'room_fixed_deg'):.2f} deg RMS; B: {median('B', 'room_fixed_deg'):.2f} |",
        f"| `hard_iron_changed` | the magnetometer's offset steps by more than {s.max_offset_change_uT:g} uT between {s.offset_window_s:g} s windows (the split where the windows' mean "
        "residuals differ most) | " + each("offset_change_uT") + " uT"
        + f" | `iron`: {median('iron', 'offset_step_uT'):.1f} uT from {median('iron', 'disturbed_from_s'):.1f} s |",
        "| `north_not_identified` | north's 1-sigma (the field fit's, the offset's prior where the magnetometer does not turn enough to see "
        f"it, the vertical's, q_body's and the clock's carried in) over {s.max_north_deg:g} deg | " + "; ".join(f"{t}: {rows[t]['north_sigma_deg']:.1f} deg" for t in north)
        + f" | `lowrot`: {median('lowrot', 'north_deg'):.1f} deg; `translation`: {median('translation', 'north_deg'):.1f} |",
        f"| `body_not_identified` | q_body's 1-sigma over {s.max_body_deg:g} deg | | |",
        "| `alignment_uncertain` | what the recording leaves uncertain (each stated 1-sigma, carried through the score) moves the total RMSE by "
        f"more than {accept.max_score_sigma_deg:g} deg (1-sigma; `--score-tolerance`) | " + (" and ".join(sorted({r["trial"][:2] for r in _broad_rows("rig") if r["status"] != "ok"}))
                                                                  or "-") + ", by the rig | `gapfill`: "
        + _lab_failed("gapfill").split(" (")[0] + " |",
        "| `rates_mirrored`, `rates_disagree` | the gyro's rates are the reference's mirrored (det of their best linear map < 0), or one rotation "
        f"explains under {(1.0 - s.max_relative_rate_residual) * 100:.0f} % of the gyro's motion: the reference's quaternions in x, y, z, w order or conjugated, gyro axes swapped or a sign "
        "flipped, another recording | every mistake on 02 (bench/results/input_mistakes.md) | |",
    ])


# --- passages: a document's words with the figures a result file holds (bench/passages.py) ---------------------------

#: A field's format in a passage: ``+`` for a sign, ``,`` for thousands, then the digits after the point (``+.2f``).
FIELD = re.compile(r"(?P<plus>\+?)(?P<comma>,?)\.(?P<digits>\d+)f")


def _figure(value: str, spec: str) -> str:
    """``value`` as a result file prints it (``0.0545``, ``4,000``), rounded half up to the digits ``spec`` asks for."""
    m = FIELD.fullmatch(spec)
    if m is None:
        raise ValueError(f"a passage's field format must be like +,.2f, got {spec!r}")
    digits = int(m["digits"])
    number = Decimal(value.replace(",", "")).quantize(Decimal(1).scaleb(-digits), rounding=ROUND_HALF_UP)
    return format(number, f"{m['plus']}{m['comma']}.{digits}f")


class _Figures(dict):
    """The fields of one passage: ``KEY_J`` is the J-th figure its source ``KEY`` finds, a derived figure goes by its
    name; each formatted by its field's spec."""

    def __init__(self, found: dict[str, tuple[str, ...]], derived: dict[str, str]) -> None:
        super().__init__()
        self.found, self.derived = found, derived

    def __missing__(self, name: str) -> _Field:
        if name in self.derived:
            return _Field(self.derived[name])
        key, _, j = name.rpartition("_")
        return _Field(self.found[key][int(j)])


class _Field:
    def __init__(self, value: str) -> None:
        self.value = value

    def __format__(self, spec: str) -> str:
        return self.value if not spec else _figure(self.value, spec)  # no format: a derived text (a verdict)


def passage(name: str) -> str:
    """The passage ``name`` of :data:`passages.PASSAGES`: its template with every field the figure its result file holds
    (each source's words find the figures there, in order). A source whose words find nothing is an error: the result
    file no longer says what the document quotes."""
    from passages import PASSAGES

    template, sources, *derived = PASSAGES[name]
    found = {}
    for key, (file, words) in sources.items():
        text = (RESULTS / file).read_text()
        m = re.search(words, text)
        if m is None:
            raise ValueError(f"passage {name}: bench/results/{file} no longer has {words!r}")
        found[key] = m.groups()
    # figures computed from the found ones (a ratio, a rate): written from them, never by hand
    values = {f"{key}_{j}": float(v.replace(",", "")) for key, groups in found.items() for j, v in enumerate(groups)}
    computed = {field: v if isinstance(v := compute(values), str) else repr(float(v)) for field, compute in (derived[0] if derived else {}).items()}
    return template.format_map(_Figures(found, computed))
