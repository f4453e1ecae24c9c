"""The physics method: every alignment parameter from the raw sensors and the reference, none from
the estimator's output, so that the score is the estimator's whole error (its mean heading error
and its lag included).

Model, as for every method: ``q_ref(t_ref) = A q_dev(t_dev) B``, ``t_ref = offset + (1 + drift) t_dev``
(``A = q_world``, ``B = q_body``, :class:`~imubench.sync.alignment.Alignment`). Here

1. **Clock and q_body from the gyro.** A gyro measures ``w_dev = B w_ref + b`` (``w_ref``: the
   reference body's rate, from its attitude; ``b``: the gyro bias). The gyro's own delay (its
   low-pass filters' group delay) cannot be told apart from a clock offset by any data: the
   device's *declared* latency is taken out of the gyro's stamps before fitting (and named in
   the result), so what is left of the delay is the estimator's, and stays in the score. Both
   rates are smoothed by the same zero-phase Gaussian; the clock comes from the cross-correlation
   of the rate magnitudes (frame invariant), then a robust fit of offset and drift on the rate
   vectors, alternated with a Wahba (Kabsch) fit of ``B`` and ``b``.
2. **q_body about a single motion axis from gravity.** When the motion turns about one axis, rates
   leave the rotation about it open; the accelerometer at rest (gravity, ``f_dev = B up_ref``)
   pins it. At rest everywhere the off-centre sensors feel no centripetal or tangential
   acceleration.
3. **q_world from the vertical and the field.** The reference world's +z is up. The magnetometer
   measures ``m_dev = B R_ref(t)^T m_world + h`` (``h``: the hard-iron residual): linear in the
   field ``m_world`` and ``h``, solved together by least squares with a Gaussian prior on ``h``
   (``hard_iron_prior_uT``). North is the field's horizontal part; ``A`` is the estimator's
   declared earth convention (``enu``, ``ned``, ``nwu``, from its frame name) built on these
   two directions. An estimator without a magnetometer has no physical heading: its heading
   angle alone is fitted to the attitudes (flagged), its tilt still from physics.

A single-axis motion leaves the field's component along the motion axis and the hard-iron
residual along it indistinguishable: the prior decides, and the result says so
(``field_axis_unobservable``). A rotation-rich recording of the same rig fixes it (a rig
calibration).

The package's rooms, in the order the data pass through them: :mod:`.settings`; :mod:`.gyro` (the gyro's rates
and frame, the gross-mistake check); :mod:`.clock`; :mod:`.body` (q_body); :mod:`.vertical` (rests and gravity);
:mod:`.field` (the field, the magnetometer's offset, frame and delay); :mod:`.disturbance` (one fixed field or
not); :mod:`.heading` (q_world); :mod:`.uncertainty`; :mod:`.measure` (all of it, whatever estimator runs);
:mod:`.method` (the alignment and its registry entry); :mod:`.rig_fit` (a device aligned by a rig).
"""

from imubench.sync.physics.clock import GyroClock, gyro_clock, reference_rate_spans
from imubench.sync.physics.disturbance import FieldCheck, field_check, field_homogeneity
from imubench.sync.physics.gyro import LIKELY_CAUSES, gyro_frame, rate_mismatch, synchronised_rates_check
from imubench.sync.physics.measure import Measurement, measure_physics
from imubench.sync.physics.method import METHOD, RIG_ADVICE, align_physics
from imubench.sync.physics.rig_fit import align_rig
from imubench.sync.physics.settings import PhysicsSettings

__all__ = ["LIKELY_CAUSES", "METHOD", "RIG_ADVICE", "FieldCheck", "GyroClock", "Measurement", "PhysicsSettings",
           "align_physics", "align_rig", "field_check", "field_homogeneity", "gyro_clock", "gyro_frame", "measure_physics",
           "rate_mismatch", "reference_rate_spans", "synchronised_rates_check"]
