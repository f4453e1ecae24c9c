"""Cross-validation of a fitted alignment: the errors inside the reference intervals it was fitted on
(in-sample) and outside them (held out), beside the whole score (``fit_on``). Pure numpy."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries
from imubench.pipeline.score import CrossValidation, MaskSpec, score, select_mask
from imubench.sync.alignment import Alignment


def cross_validate(devices: dict, reference: AttitudeSeries, attitudes: Mapping[str, AttitudeSeries], method: str,
                    alignments: Mapping[str, Alignment], fit_on: Sequence[tuple[float, float]], mask: MaskSpec,
                    max_interval_s: float) -> dict:
    """Errors inside the fit interval (in-sample) and outside it (held out), beside the whole score."""
    inside = select_mask(reference, fit_on)[0]
    base = select_mask(reference, mask)[0]
    per = {}
    for label, sel in (("in_sample", base & inside), ("held_out", base & ~inside)):
        if not sel.any():
            raise ImubenchError(f"fit_on leaves no {label.replace('_', '-')} reference sample to score", option="fit_on")
        sub = score(reference.subset(sel), attitudes, align=method, alignments=alignments, max_interval_s=max_interval_s)
        per[label] = {name: d.errors for name, d in sub.devices.items()}
    return {
        name: dataclasses.replace(d, cross_validation=CrossValidation(tuple(tuple(iv) for iv in fit_on), per["in_sample"][name],
                                                                      per["held_out"][name]))
        for name, d in devices.items()
    }
