"""The group a result row belongs to: what a batch's summary and ``imubench compare`` average over; and the groups of
trials a dataset averages its recordings in (BROAD's by a trial's name, or one's own patterns)."""

from __future__ import annotations

import fnmatch
import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def group_of(row: dict[str, Any]) -> str:
    """The group a result row is summarised in: its recording (a folder's or file's name, or a table's
    reference file), or its simulated trial."""
    rec = row.get("recording")
    if isinstance(rec, str) and rec:  # (a table's empty cell is NaN)
        if rec.startswith("{"):
            from imubench.io import split_stream

            return Path(split_stream(json.loads(rec)["reference"])[0]).name
        return Path(rec).name
    return f"trial {row['trial']}"


#: BROAD's groups of trials, in its order (its ``data_mat/trials.json``): every trial; the undisturbed ones by motion,
#: speed and breaks; the disturbed ones by their disturbance.
BROAD_GROUPS = ("all_trials", "undisturbed", "rotation", "translation", "combined", "slow", "fast", "no_breaks", "with_breaks",
                "disturbed", "tapping", "vibration", "stationary_magnet", "attached_magnet", "office_environment", "mixed")
#: A disturbed trial's group -> the words of its name that name it (BROAD's: ``24_disturbed_tapping_A``,
#: ``27_disturbed_phone_vibration_B``, ``31_disturbed_stationary_magnet_D``, ``32_disturbed_attached_magnet_1cm``,
#: ``37_disturbed_office_A``, ``39_disturbed_mixed``).
_DISTURBANCES = {"tapping": ("tapping",), "vibration": ("vibration",), "stationary_magnet": ("stationary", "magnet"),
                 "attached_magnet": ("attached", "magnet"), "office_environment": ("office",), "mixed": ("mixed",)}


def trial_groups(recording: str, patterns: Mapping[str, Sequence[str]] | None = None) -> tuple[str, ...]:
    """The groups a recording is averaged in, from its name: every recording is in ``all_trials``; a name in BROAD's
    scheme (``07_undisturbed_fast_rotation_B.hdf5``, ``09_undisturbed_fast_rotation_with_breaks_B``, the
    ``#stream`` and the extension ignored) is in BROAD's groups for it (:data:`BROAD_GROUPS`: an undisturbed trial
    by its motion, speed and breaks, a disturbed one by its disturbance), as BROAD's own ``trials.json`` puts it;
    ``patterns`` (group -> shell patterns on the name, as ``fnmatch``'s) add groups of one's own for another dataset."""
    name = Path(recording.split("#", 1)[0]).name
    stem = name.split(".", 1)[0].lower()
    words = [w for w in re.split(r"[^a-z0-9]+", stem) if w]
    out = ["all_trials"]
    if "undisturbed" in words:
        out.append("undisturbed")
        out += [w for w in ("rotation", "translation", "combined", "slow", "fast") if w in words]
        with_breaks = any(a == "with" and b == "breaks" for a, b in zip(words, words[1:]))
        out.append("with_breaks" if with_breaks else "no_breaks")
    elif "disturbed" in words:
        out.append("disturbed")
        out += [g for g, need in _DISTURBANCES.items() if all(w in words for w in need)]
    for group, pats in (patterns or {}).items():
        if any(fnmatch.fnmatchcase(name, p) or fnmatch.fnmatchcase(recording, p) for p in pats) and group not in out:
            out.append(group)
    order = {g: k for k, g in enumerate(BROAD_GROUPS)}
    return tuple(sorted(out, key=lambda g: order.get(g, len(order))))


def group_means(values: Mapping[str, float], patterns: Mapping[str, Sequence[str]] | None = None) -> dict[str, dict[str, float]]:
    """Per group (:func:`trial_groups` of each recording), the mean of ``values`` (recording -> a number, an error in
    degrees) over its recordings and how many (``{"mean": ..., "n": ...}``), as BROAD averages a trial group: every
    recording weighs alike. Groups in BROAD's order, then one's own in the order first met; a group no recording is in
    is left out."""
    members: dict[str, list[float]] = {}
    for recording, value in values.items():
        for g in trial_groups(recording, patterns):
            members.setdefault(g, []).append(float(value))
    order = {g: k for k, g in enumerate(BROAD_GROUPS)}
    ranked = sorted(members, key=lambda g: (order.get(g, len(order)), list(members).index(g)))
    return {g: {"mean": float(np.mean(members[g])), "n": len(members[g])} for g in ranked}
