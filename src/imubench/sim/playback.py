"""Exact sensor truth from a prescribed motion of the L-frame, by kinematic playback.

For every sample the joint positions, velocities and accelerations of the motion are
written into MuJoCo's state and ``mj_inverse`` evaluates the sensors: each sample is
independent and bit-identical between runs (``mj_forward`` would overwrite ``qacc`` with
free dynamics). The L-frame's three hinges are yaw (z), pitch (y) and roll (x) in that
order, so ``qpos = [yaw, pitch, roll]`` are the intrinsic ZYX Euler angles of
``q_world_lframe`` and ``qvel``, ``qacc`` their first and second time derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.resources import as_file, files
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from imubench.core.errors import ImubenchError
from imubench.core.series import check_timestamps

if TYPE_CHECKING:
    import mujoco

FloatArray = NDArray[np.float64]

MODEL = "lframe_tripod"
JOINTS = ("yaw", "pitch", "roll")
MARKERS = ("V0", "V1", "V2", "V3")
SENSOR_SITES = ("wb3", "ic3")


def load_model(name: str = MODEL) -> mujoco.MjModel:
    """The MJCF model ``sim_models/<name>.xml`` shipped with imubench."""
    import mujoco

    resource = files("imubench.sim_models") / f"{name}.xml"
    if not resource.is_file():
        have = sorted(p.name[:-4] for p in files("imubench.sim_models").iterdir() if p.name.endswith(".xml"))
        raise ImubenchError(f"no model {name!r}: the models are {have}")
    with as_file(resource) as path:
        return mujoco.MjModel.from_xml_path(str(path))


@dataclass(frozen=True)
class SiteTruth:
    """True signals of one sensor site, all in the site's frame (the L-frame's axes).

    Attributes:
        gyr_rad_s: angular rate, rad/s, (T, 3).
        acc_m_s2: specific force (gravity, centripetal and tangential terms), m/s^2, (T, 3).
        mag_uT: magnetic field, microtesla, (T, 3).
        q_world_site: orientation, rotates site coordinates into the world frame, (T, 4).
        pos_m: position in the world frame, metres, (T, 3).
    """

    gyr_rad_s: FloatArray
    acc_m_s2: FloatArray
    mag_uT: FloatArray
    q_world_site: FloatArray
    pos_m: FloatArray


@dataclass(frozen=True)
class Truth:
    """Truth of one played-back motion.

    Attributes:
        t_s: true time, seconds, (T,).
        q_world_lframe: the L-frame's orientation, (T, 4).
        sites: sensor site name -> :class:`SiteTruth`.
        markers_m: marker name -> world position in metres, (T, 3).
    """

    t_s: FloatArray
    q_world_lframe: FloatArray
    sites: MappingProxyType
    markers_m: MappingProxyType


def playback(
    t_s: ArrayLike,
    qpos: ArrayLike,
    qvel: ArrayLike,
    qacc: ArrayLike,
    *,
    magnetic_uT: ArrayLike = (0.0, 20.0, -40.0),
    model: mujoco.MjModel | None = None,
) -> Truth:
    """Sensor and marker truth of the motion ``qpos(t)`` (rad), ``qvel`` (rad/s), ``qacc`` (rad/s^2).

    Args:
        t_s: sample times, seconds, (T,).
        qpos, qvel, qacc: (T, 3) yaw, pitch, roll and their derivatives.
        magnetic_uT: the Earth's field in the world frame, microtesla.
        model: a loaded model (default: :func:`load_model`).
    """
    import mujoco

    t = check_timestamps(t_s, "playback times")
    arrays = [np.asarray(a, dtype=float) for a in (qpos, qvel, qacc)]
    for name, a in zip(("qpos", "qvel", "qacc"), arrays):
        if a.shape != (len(t), 3) or not np.isfinite(a).all():
            raise ImubenchError(f"expected finite {name} of shape ({len(t)}, 3), got {a.shape}")
    m = model if model is not None else load_model()
    m.opt.magnetic[:] = np.asarray(magnetic_uT, dtype=float)
    d = mujoco.MjData(m)
    if m.nq != 3 or m.nv != 3 or [m.jnt_qposadr[m.joint(j).id] for j in JOINTS] != [0, 1, 2]:
        raise ImubenchError(f"the model must have exactly the hinges {JOINTS}, in that order, and no other joint")
    sensors = {
        s: [(m.sensor(f"{s}_{k}").adr[0], m.sensor(f"{s}_{k}").dim[0]) for k in ("gyro", "acc", "mag", "quat")]
        for s in SENSOR_SITES
    }
    site_ids = {s: m.site(s).id for s in (*SENSOR_SITES, *MARKERS)}
    body = m.body("lframe").id
    n = len(t)
    sdata = np.empty((n, m.nsensordata))
    all_sites = np.empty((n, m.nsite, 3))
    q_body = np.empty((n, 4))
    qp, qv, qa = arrays
    for k in range(n):  # plain slice copies: this loop is the simulator's hot path
        d.qpos[:] = qp[k]
        d.qvel[:] = qv[k]
        d.qacc[:] = qa[k]
        mujoco.mj_inverse(m, d)
        sdata[k] = d.sensordata
        all_sites[k] = d.site_xpos
        q_body[k] = d.xquat[body]
    site_pos = {name: all_sites[:, i].copy() for name, i in site_ids.items()}  # the sites used, each once
    del all_sites
    sites = {}
    for s, slots in sensors.items():  # views of the sensor data: each value is held once
        gyr, acc, mag, quat = (sdata[:, a : a + n_] for a, n_ in slots)
        sites[s] = SiteTruth(gyr, acc, mag, quat, site_pos[s])
    markers = {mk: site_pos[mk] for mk in MARKERS}
    return Truth(t, q_body, MappingProxyType(sites), MappingProxyType(markers))
