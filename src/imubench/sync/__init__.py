"""Synchronisation and frame alignment: the model that relates a device's recording to the reference.

    q_ref(t_ref) = q_world * q_dev(t_dev) * q_body,    t_ref = offset_s + (1 + drift_ppm 1e-6) t_dev

:class:`~imubench.sync.alignment.Alignment` holds one device's estimate (or its truth, for a
synthetic recording) and applies it. Pure numpy; no I/O.
"""

from imubench.sync.alignment import Acceptance, Alignment, accept, alignment_from_truth

__all__ = ["Acceptance", "Alignment", "accept", "alignment_from_truth"]
