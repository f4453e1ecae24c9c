"""imubench: measure how well IMUs and attitude filters estimate orientation.

Conventions used everywhere in the package:

* Quaternions are scalar-first ``[w, x, y, z]``.
* ``q_ab`` rotates frame-b coordinates into frame a (``v_a = q_ab v_b q_ab*``), so
  ``q_ac = q_ab * q_bc``. Attitude series name the two frames: ``parent`` (a) and
  ``child`` (b).
* Units: seconds, rad/s, m/s^2, microtesla, metres; degrees only in reports and Euler
  outputs.

The pure-numpy core lives in :mod:`imubench.core`, :mod:`imubench.core.markers`,
:mod:`imubench.measures.metrics` and :mod:`imubench.pipeline.score`; file formats in :mod:`imubench.io`.
"""

from importlib.metadata import PackageNotFoundError, version

from imubench.core.errors import ImubenchError

try:
    __version__ = version("imubench")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

__all__ = ["ImubenchError", "__version__"]
