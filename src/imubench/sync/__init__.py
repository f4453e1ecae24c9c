"""Synchronisation and frame alignment: the model that relates a device's recording to the reference.

    q_ref(t_ref) = q_world * q_dev(t_dev) * q_body,    t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev

:class:`~imubench.sync.alignment.Alignment` holds one device's estimate (or its truth, for a
synthetic recording) and applies it. The methods that estimate one are the registry
:data:`~imubench.sync.methods.METHODS` (``fast``, ``ga-dtw``, ``physics``, ``rig``, ``none``, ``truth``, and
those other packages add through the entry-point group ``imubench.methods``); each built-in one is
written beside its algorithm (``METHOD`` in :mod:`~imubench.sync.fast`, :mod:`~imubench.sync.ga_dtw`,
:mod:`~imubench.sync.physics`, :mod:`~imubench.sync.calibrate`). Pure numpy; no I/O.
"""

from imubench.sync.alignment import Acceptance, Alignment, accept, alignment_from_truth

__all__ = ["Acceptance", "Alignment", "accept", "alignment_from_truth"]
