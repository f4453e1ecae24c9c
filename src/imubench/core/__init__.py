"""The pure numpy/scipy core: rotations, data types, resampling, the project exception.

Nothing here imports file I/O, MuJoCo, python-can or matplotlib.
"""

from imubench.core.errors import ImubenchError
from imubench.core.resample import Resampled, slerp
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries, Recording, Series

__all__ = [
    "AttitudeSeries",
    "ImubenchError",
    "ImuSeries",
    "MarkerSeries",
    "Recording",
    "Resampled",
    "Series",
    "slerp",
]
