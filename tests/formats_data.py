"""Small valid recordings of every format, for the contract and corruption tests."""

import numpy as np
from scipy.spatial.transform import Rotation

from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries
from imubench.io import broad

N = 40


def attitude(seed=1, irregular=False, gaps=True):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.02, 0.09, N)) if irregular else np.arange(N) * 0.01 + 3.0
    q = Rotation.random(N, random_state=rng).as_quat(scalar_first=True)
    keep = np.ones(N, bool)
    if gaps:
        keep[[5, 6, 20]] = False
    return AttitudeSeries(
        t[keep], q[keep], "vicon_world", "lframe", clock="vicon", gap_t_s=t[~keep],
        masks={"movement": rng.random(keep.sum()) > 0.5} if gaps else {},
    )


def imu(seed=2, mag=True):
    rng = np.random.default_rng(seed)
    t = np.arange(N) / 200.0
    gyr = rng.normal(0, 2, (N, 3))
    acc = rng.normal(0, 1, (N, 3)) + [0, 0, 9.81]
    m = rng.normal(0, 5, (N, 3)) + [20, 0, -40] if mag else None
    return ImuSeries(t, gyr, acc, m, frame="wb3", clock="wb3")


def wb3_imu(seed=5, n=N):
    """A WB-3 stream on its ADC grid (whole counts of every sensor)."""
    from imubench.hwdrivers.wb3 import protocol

    rng = np.random.default_rng(seed)
    counts = {"gyr": rng.integers(0, 4096, (n, 3)), "acc": rng.integers(1900, 2200, (n, 3)), "mag": rng.integers(1900, 2200, (n, 3))}
    counts["acc"][:, 2] = 2048 + 1024  # about 9.8 m/s^2 up
    t = 100.0 + np.arange(n) / 200.0
    phys = {k: protocol.to_physical(v, k) for k, v in counts.items()}
    return ImuSeries(t, phys["gyr"], phys["acc"], phys["mag"], frame=protocol.SENSOR, clock="wb3")


def markers(seed=3):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-2, 2, (N, 4, 3))
    pos[3, 1] = np.nan
    pos[10:14, 2] = np.nan
    return MarkerSeries(np.arange(N) / 100.0, pos, ("V0", "V1", "V2", "V3"), frame="vicon_world")


def broad_pair(seed=4):
    i = imu(seed)
    q = Rotation.random(N, random_state=np.random.default_rng(seed)).as_quat(scalar_first=True)
    keep = np.ones(N, bool)
    keep[[0, 1, 17]] = False
    opt = AttitudeSeries(i.t_s[keep], q[keep], broad.PARENT, broad.CHILD, gap_t_s=i.t_s[~keep],
                         masks={"movement": np.arange(keep.sum()) > 5})
    return i, opt


def write_example(fmt, path):
    """Write a valid file of format ``fmt`` at ``path``; returns what was written."""
    from imubench import io

    if fmt == "broad-hdf5":
        pair = broad_pair()
        broad.write(*pair, path)
        return pair
    series = {"attitude-csv": attitude(), "imu-csv": imu(), "ic3-log": attitude(irregular=True, gaps=False),
              "vicon-csv": markers(), "c3d": markers(), "wb3-can": wb3_imu()}[fmt]
    io.write(series, path, format=fmt)
    return series


SUFFIX = {"attitude-csv": ".csv", "imu-csv": ".csv", "ic3-log": ".ic3.csv", "vicon-csv": ".csv", "c3d": ".c3d",
          "broad-hdf5": ".hdf5", "wb3-can": ".can.csv"}
