"""ctypes binding of InterSense's isense library (``libisense.so``, ``isense.dll``), for the InertiaCube3.

InterSense ships no Python wrapper; this binds the C API of ``isense.h``: open and close a
tracker, read its configuration (whose first field is the library version), configure a
station (Euler angles, time stamps), read tracking data, and the ring buffer that keeps
every sample between reads (``ISD_GetTrackingData`` alone returns only the newest one).

The station structures changed between library versions while keeping their size (444
bytes of station data), so reading them with the wrong layout gives plausible garbage, not
an error. The binding therefore reads ``LibVersion`` first and picks the layout for it:

* ``"4"``: library 4.2xx (header 4.237): after the raw gyro, MeasQuality and three reserved
  bytes, the time stamp in whole seconds and microseconds, the OS time stamp, 56 reserved
  floats and the magnetometer (``MagBodyFrame``, gauss);
* ``"3"``: library 3.x (the 2002 header): 64 reserved words after the raw gyro, no split
  time stamp, no magnetometer, and a station configuration without ``GetExtendedData``.

Any other version is refused (:class:`~imubench.core.errors.ImubenchError`) rather than
read with a guessed layout. Types follow the SDK's ``types.h`` for Linux and Windows:
``DWORD``, ``LONG`` and ``Bool`` are 32-bit, ``WORD`` 16-bit, ``BYTE`` 8-bit.
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass
from typing import Any

from imubench.core.errors import ImubenchError

DWORD = ctypes.c_uint32
LONG = ctypes.c_int32
Bool = ctypes.c_int32
WORD = ctypes.c_uint16
BYTE = ctypes.c_uint8
Hwnd = ctypes.c_void_p
FLOAT = ctypes.c_float

MAX_STATIONS = 8
MAX_BUTTONS = 8
MAX_CHANNELS = 10
MAX_AUX_INPUTS = 4
EULER = 1
QUATERNION = 2
GAUSS_TO_UT = 100.0


class TrackerInfo(ctypes.Structure):
    """``ISD_TRACKER_INFO_TYPE`` (the same in layouts 3 and 4)."""

    _fields_ = [
        ("LibVersion", FLOAT), ("TrackerType", DWORD), ("TrackerModel", DWORD), ("Port", DWORD),
        ("RecordsPerSec", DWORD), ("KBitsPerSec", FLOAT), ("SyncState", DWORD), ("SyncRate", FLOAT),
        ("SyncPhase", DWORD), ("Interface", DWORD), ("UltTimeout", DWORD), ("UltVolume", DWORD),
        ("dwReserved4", DWORD), ("FirmwareRev", FLOAT), ("fReserved2", FLOAT), ("fReserved3", FLOAT),
        ("fReserved4", FLOAT), ("LedEnable", Bool), ("bReserved2", Bool), ("bReserved3", Bool), ("bReserved4", Bool),
    ]


_STATION_INFO_HEAD = [
    ("ID", DWORD), ("State", Bool), ("Compass", Bool), ("InertiaCube", LONG), ("Enhancement", DWORD),
    ("Sensitivity", DWORD), ("Prediction", DWORD), ("AngleFormat", DWORD), ("TimeStamped", Bool),
    ("GetInputs", Bool), ("GetEncoderData", Bool), ("CompassCompensation", BYTE), ("ImuShockSuppression", BYTE),
    ("UrmRejectionFactor", BYTE), ("bReserved2", BYTE), ("CoordFrame", DWORD), ("AccelSensitivity", DWORD),
]
_STATION_DATA_HEAD = [
    ("TrackingStatus", BYTE), ("NewData", BYTE), ("CommIntegrity", BYTE), ("BatteryState", BYTE),
    ("Euler", FLOAT * 3), ("Quaternion", FLOAT * 4), ("Position", FLOAT * 3), ("TimeStamp", FLOAT),
    ("StillTime", FLOAT), ("BatteryLevel", FLOAT), ("CompassYaw", FLOAT), ("ButtonState", Bool * MAX_BUTTONS),
    ("AnalogData", ctypes.c_int16 * MAX_CHANNELS), ("AuxInputs", BYTE * MAX_AUX_INPUTS),
    ("AngularVelBodyFrame", FLOAT * 3), ("AngularVelNavFrame", FLOAT * 3), ("AccelBodyFrame", FLOAT * 3),
    ("AccelNavFrame", FLOAT * 3), ("VelocityNavFrame", FLOAT * 3), ("AngularVelRaw", FLOAT * 3),
]
_TAILS = {
    "4": (
        [("fReserved1", FLOAT), ("fReserved2", FLOAT), ("TipOffset", FLOAT * 3), ("fReserved3", FLOAT),
         ("GetCameraData", Bool), ("GetAuxInputs", Bool), ("GetCovarianceData", Bool), ("GetExtendedData", Bool)],
        [("MeasQuality", BYTE), ("bReserved2", BYTE), ("bReserved3", BYTE), ("bReserved4", BYTE),
         ("TimeStampSeconds", DWORD), ("TimeStampMicroSec", DWORD), ("OSTimeStampSeconds", DWORD),
         ("OSTimeStampMicroSec", DWORD), ("Reserved", FLOAT * 56), ("MagBodyFrame", FLOAT * 3)],
    ),
    "3": (
        [("dwReserved3", DWORD), ("dwReserved4", DWORD), ("TipOffset", FLOAT * 3), ("fReserved4", FLOAT),
         ("GetCameraData", Bool), ("GetAuxInputs", Bool), ("GetCovarianceData", Bool), ("bReserved4", Bool)],
        [("Reserved", DWORD * 64)],
    ),
}


@dataclass(frozen=True)
class Layout:
    """The station structures of one library generation."""

    name: str
    station_info: type[ctypes.Structure]
    station_data: type[ctypes.Structure]
    tracking_data: type[ctypes.Structure]


def _layout(name: str) -> Layout:
    info_tail, data_tail = _TAILS[name]
    info = type(f"StationInfoV{name}", (ctypes.Structure,), {"_fields_": _STATION_INFO_HEAD + info_tail})
    data = type(f"StationDataV{name}", (ctypes.Structure,), {"_fields_": _STATION_DATA_HEAD + data_tail})
    tracking = type(f"TrackingDataV{name}", (ctypes.Structure,), {"_fields_": [("Station", data * MAX_STATIONS)]})
    return Layout(name, info, data, tracking)


LAYOUTS = {name: _layout(name) for name in _TAILS}


def layout_for_version(lib_version: float) -> Layout:
    """The structure layout of isense library ``lib_version``; an error for a version not known here."""
    v = round(float(lib_version), 3)
    if 4.2 <= v < 5.0:
        return LAYOUTS["4"]
    if 3.0 <= v < 4.0:
        return LAYOUTS["3"]
    raise ImubenchError(
        f"isense library version {v:g}: its structure layout is not known to imubench (known: 3.x, from the 2002"
        " header, and 4.2xx, from the 4.237 header); reading it with a guessed layout would give wrong samples"
    )


@dataclass(frozen=True)
class Ic3Sample:
    """One InertiaCube3 sample.

    Attributes:
        device_time_s: the tracker's time stamp (seconds, its own clock).
        euler_deg: yaw, pitch, roll (intrinsic Z-Y'-X'', degrees) of the sensor in its NED earth frame.
        q_wxyz: the same orientation as a quaternion ``q_ned_ic3``.
        gyr_rad_s, acc_m_s2: body-frame angular rate and specific force.
        mag_uT: body-frame field (layout 4 only, else None).
        tracking_status: 0 when tracking is lost.
    """

    device_time_s: float
    euler_deg: tuple[float, float, float]
    q_wxyz: tuple[float, float, float, float]
    gyr_rad_s: tuple[float, float, float]
    acc_m_s2: tuple[float, float, float]
    mag_uT: tuple[float, float, float] | None
    tracking_status: int


class IsenseLibrary:
    """The isense shared library, with every function's prototype declared."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        try:
            self.lib = ctypes.CDLL(os.fspath(path))
        except OSError as err:
            raise ImubenchError(f"cannot load the isense library: {err}", source=path) from None
        self.path = os.fspath(path)
        lib = self.lib
        p = ctypes.POINTER
        protos: dict[str, tuple[Any, list[Any]]] = {
            "ISD_OpenTracker": (ctypes.c_int, [Hwnd, DWORD, Bool, Bool]),
            "ISD_CloseTracker": (Bool, [ctypes.c_int]),
            "ISD_GetTrackerConfig": (Bool, [ctypes.c_int, p(TrackerInfo), Bool]),
            "ISD_GetStationConfig": (Bool, [ctypes.c_int, ctypes.c_void_p, WORD, Bool]),
            "ISD_SetStationConfig": (Bool, [ctypes.c_int, ctypes.c_void_p, WORD, Bool]),
            "ISD_GetTrackingData": (Bool, [ctypes.c_int, ctypes.c_void_p]),
            "ISD_RingBufferSetup": (Bool, [ctypes.c_int, WORD, ctypes.c_void_p, DWORD]),
            "ISD_RingBufferStart": (Bool, [ctypes.c_int, WORD]),
            "ISD_RingBufferStop": (Bool, [ctypes.c_int, WORD]),
            "ISD_RingBufferQuery": (Bool, [ctypes.c_int, WORD, ctypes.c_void_p, p(DWORD), p(DWORD)]),
        }
        for name, (restype, argtypes) in protos.items():
            try:
                fn = getattr(lib, name)
            except AttributeError:
                raise ImubenchError(f"the library has no {name}: is it InterSense's isense library?", source=path) from None
            fn.restype, fn.argtypes = restype, argtypes

    def open(self, port: int = 0, *, station: int = 1, ring_samples: int = 1024) -> Tracker:
        """Open the tracker on ``port`` (0: find it) and configure ``station`` for time-stamped Euler output."""
        return Tracker(self, port, station=station, ring_samples=ring_samples)


class Tracker:
    """An open InterSense tracker, one station, its ring buffer running. Use as a context manager."""

    def __init__(self, library: IsenseLibrary, port: int = 0, *, station: int = 1, ring_samples: int = 1024) -> None:
        if not 1 <= station <= MAX_STATIONS:
            raise ImubenchError(f"station must be 1..{MAX_STATIONS}, got {station}")
        self.library, self.station = library, station
        lib = library.lib
        handle = lib.ISD_OpenTracker(None, port, 0, 0)
        if handle <= 0:
            raise ImubenchError(f"no InterSense tracker answered on port {port} (ISD_OpenTracker returned {handle})", source=library.path)
        self.handle = handle
        try:
            info = TrackerInfo()
            if not lib.ISD_GetTrackerConfig(handle, ctypes.byref(info), 0):
                raise ImubenchError("ISD_GetTrackerConfig failed", source=library.path)
            self.lib_version = float(info.LibVersion)
            self.model = int(info.TrackerModel)
            self.layout = layout_for_version(self.lib_version)
            cfg = self.layout.station_info()
            if not lib.ISD_GetStationConfig(handle, ctypes.byref(cfg), station, 0):
                raise ImubenchError(f"ISD_GetStationConfig failed for station {station}", source=library.path)
            cfg.State, cfg.TimeStamped, cfg.AngleFormat = 1, 1, EULER
            if not lib.ISD_SetStationConfig(handle, ctypes.byref(cfg), station, 0):
                raise ImubenchError(f"ISD_SetStationConfig failed for station {station}", source=library.path)
            self._ring = (self.layout.station_data * ring_samples)()
            self.ring_samples = ring_samples
            if not (lib.ISD_RingBufferSetup(handle, station, self._ring, ring_samples) and lib.ISD_RingBufferStart(handle, station)):
                raise ImubenchError("the ring buffer could not be started", source=library.path)
            self._data = self.layout.tracking_data()
        except BaseException:
            lib.ISD_CloseTracker(handle)
            raise

    def pending(self) -> int:
        """Samples waiting in the ring buffer."""
        head, tail = DWORD(), DWORD()
        current = self.layout.station_data()
        if not self.library.lib.ISD_RingBufferQuery(self.handle, self.station, ctypes.byref(current), ctypes.byref(head), ctypes.byref(tail)):
            return 0
        return (head.value - tail.value) % self.ring_samples

    def read(self) -> list[Ic3Sample]:
        """Every sample the ring buffer holds, oldest first (empties it)."""
        lib, out = self.library.lib, []
        for _ in range(self.ring_samples + 1):
            if not lib.ISD_GetTrackingData(self.handle, ctypes.byref(self._data)):
                raise ImubenchError("ISD_GetTrackingData failed: the tracker stopped answering", source=self.library.path)
            st = self._data.Station[self.station - 1]
            if not st.NewData:
                break
            out.append(self._sample(st))
        return out

    def _sample(self, st: Any) -> Ic3Sample:
        if self.layout.name == "4":
            t = st.TimeStampSeconds + st.TimeStampMicroSec * 1e-6
            mag = tuple(GAUSS_TO_UT * v for v in st.MagBodyFrame)
        else:
            t, mag = float(st.TimeStamp), None
        return Ic3Sample(t, tuple(st.Euler), tuple(st.Quaternion), tuple(st.AngularVelBodyFrame), tuple(st.AccelBodyFrame),
                         mag, int(st.TrackingStatus))

    def close(self) -> None:
        if self.handle is not None:
            self.library.lib.ISD_RingBufferStop(self.handle, self.station)
            self.library.lib.ISD_CloseTracker(self.handle)
            self.handle = None

    def __enter__(self) -> Tracker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
