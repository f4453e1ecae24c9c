"""The pipeline: files or a recording folder -> a :class:`Session` -> health, estimate, align, score, the absolute score,
cross-validation -> a :class:`ScoreResult` (docs/architecture.md).

This module is its face: what the floors above (``report``, ``experiments``, ``cli``) use, they take from here, never
from the pipeline's rooms or from ``sync``, ``measures`` and ``estimators`` below it. The rooms:
:mod:`~imubench.pipeline.session` (the Session), :mod:`~imubench.pipeline.loading` (files -> a Session, saved
alignments and rigs), :mod:`~imubench.pipeline.evaluation` (``evaluate()`` and ``calibrate()``),
:mod:`~imubench.pipeline.score` (SLERP onto the reference, metrics over a mask), :mod:`~imubench.pipeline.absolute`,
:mod:`~imubench.pipeline.score_sigma`, :mod:`~imubench.pipeline.crossval` and :mod:`~imubench.pipeline.groups`.

The names are loaded when first used (a command that scores attitudes does not import what it does not run).
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

#: name -> the module that defines it
_FACE: dict[str, str] = {
    # running it
    "evaluate": "imubench.pipeline.evaluation", "calibrate": "imubench.pipeline.evaluation",
    "estimate_devices": "imubench.pipeline.evaluation",
    "Session": "imubench.pipeline.session",
    "load_session": "imubench.pipeline.loading", "load_rig": "imubench.pipeline.loading",
    "load_alignments": "imubench.pipeline.loading", "load_imu": "imubench.pipeline.loading",
    "reference_delay": "imubench.pipeline.loading",
    # its options and what it returns
    "METHODS": "imubench.sync.methods", "scoring_kind": "imubench.sync.methods", "AlignOptions": "imubench.sync.methods",
    "Acceptance": "imubench.sync", "Alignment": "imubench.sync", "Rig": "imubench.sync.rig",
    "GaDtwSettings": "imubench.sync.ga_dtw", "RIG_TOLERANCE_DEG": "imubench.sync.calibrate",
    "ScoreResult": "imubench.pipeline.score", "DeviceScore": "imubench.pipeline.score", "FromStart": "imubench.pipeline.score",
    "AbsoluteScore": "imubench.pipeline.score", "CrossValidation": "imubench.pipeline.score",
    "per_sample_errors": "imubench.pipeline.score", "resolve_intervals": "imubench.pipeline.score",
    "DEFAULT_MAX_INTERVAL_S": "imubench.pipeline.score",
    "group_of": "imubench.pipeline.groups", "trial_groups": "imubench.pipeline.groups", "group_means": "imubench.pipeline.groups",
    "BROAD_GROUPS": "imubench.pipeline.groups",
    # the measures a report computes from a result's samples
    "ErrorStats": "imubench.measures.metrics", "paired_block": "imubench.measures.metrics",
    "paired_rms_difference": "imubench.measures.metrics", "broad_errors_rad": "imubench.measures.metrics",
    "debiased_rms_ci": "imubench.measures.metrics", "euler_errors_deg": "imubench.measures.metrics", "rms": "imubench.measures.metrics",
    "DEFAULT_WINDOWS": "imubench.measures.over_time", "parse_window": "imubench.measures.over_time",
    "Thresholds": "imubench.measures.over_time",
    # a dataset's own synchronisation against physics (imubench audit)
    "audit": "imubench.sync.audit", "Audit": "imubench.sync.audit", "audit_rows": "imubench.sync.audit",
}
_RENAMED = {"audit_rows": "table_rows"}

__all__ = sorted(_FACE)


def __getattr__(name: str) -> Any:
    if name not in _FACE:
        raise AttributeError(f"module 'imubench.pipeline' has no attribute {name!r}")
    value = getattr(import_module(_FACE[name]), _RENAMED.get(name, name))
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
