"""Exact sensor truth from a prescribed motion of the L-frame, by kinematic playback.

For every sample the joint positions, velocities and accelerations of the motion are
written into MuJoCo's state and ``mj_inverse`` evaluates the sensors: each sample is
independent and bit-identical between runs (``mj_forward`` would overwrite ``qacc`` with
free dynamics). The L-frame's three hinges are yaw (z), pitch (y) and roll (x) in that
order, so ``qpos = [yaw, pitch, roll]`` are the intrinsic ZYX Euler angles of
``q_world_lframe`` and ``qvel``, ``qacc`` their first and second time derivatives.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib.resources import as_file, files
from pathlib import Path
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


@functools.cache
def _inverse_loop():
    """The playback loop compiled by numba, calling MuJoCo's own ``mj_inverse`` from the bindings'
    C library (the same code the bindings run, with no Python between samples), or None where that
    library cannot be found. It releases the GIL, so two threads play two halves of a stretch at once.
    Made once per process on first use: numba cannot cache a loop that calls a C library's address."""
    import ctypes

    import mujoco
    from numba import njit

    library = Path(mujoco.__file__).parent / f"libmujoco.so.{mujoco.__version__}"
    if not library.is_file():
        return None
    inverse = ctypes.CDLL(str(library)).mj_inverse
    inverse.restype = None
    inverse.argtypes = [ctypes.c_size_t, ctypes.c_size_t]  # const mjModel*, mjData*: addresses

    @njit(nogil=True)
    def loop(m_addr, d_addr, qpos, qvel, qacc, sensordata, site_xpos, xquat, body, qp, qv, qa, sdata, sites, quat):  # pragma: no cover - compiled
        for k in range(qp.shape[0]):
            for j in range(3):
                qpos[j] = qp[k, j]
                qvel[j] = qv[k, j]
                qacc[j] = qa[k, j]
            inverse(m_addr, d_addr)
            for j in range(sensordata.shape[0]):
                sdata[k, j] = sensordata[j]
            for i in range(site_xpos.shape[0]):
                for j in range(3):
                    sites[k, i, j] = site_xpos[i, j]
            for j in range(4):
                quat[k, j] = xquat[body, j]

    return loop


class Player:
    """Kinematic playback of ``model``: joint motion -> :class:`Truth`, one stretch of a trial at a time.

    Each sample is independent (``mj_inverse`` at the given ``qpos, qvel, qacc``), so stretches
    played apart give exactly the samples of one long playback. ``threads`` MjData play
    interleaved parts of a stretch at once (the compiled loop releases the GIL); the Python loop
    of the bindings is the fallback and the reference it is tested against.

    Args:
        model: a loaded model (default: :func:`load_model`).
        magnetic_uT: the Earth's field in the world frame, microtesla.
        threads: how many MjData play at once.
        compiled: False for the bindings' Python loop.
    """

    def __init__(self, model: mujoco.MjModel | None = None, *, magnetic_uT: ArrayLike = (0.0, 20.0, -40.0), threads: int = 2,
                 compiled: bool = True) -> None:
        import mujoco

        m = model if model is not None else load_model()
        if m.nq != 3 or m.nv != 3 or [m.jnt_qposadr[m.joint(j).id] for j in JOINTS] != [0, 1, 2]:
            raise ImubenchError(f"the model must have exactly the hinges {JOINTS}, in that order, and no other joint")
        m.opt.magnetic[:] = np.asarray(magnetic_uT, dtype=float)
        self.model = m
        self.sensors = {
            s: [(m.sensor(f"{s}_{k}").adr[0], m.sensor(f"{s}_{k}").dim[0]) for k in ("gyro", "acc", "mag", "quat")]
            for s in SENSOR_SITES
        }
        self.site_ids = {s: m.site(s).id for s in (*SENSOR_SITES, *MARKERS)}
        self.body = m.body("lframe").id
        self.loop = _inverse_loop() if compiled else None
        self.data = [mujoco.MjData(m) for _ in range(max(1, int(threads)) if self.loop is not None else 1)]
        self._pool = None

    def __call__(self, t_s: ArrayLike, qpos: ArrayLike, qvel: ArrayLike, qacc: ArrayLike) -> Truth:
        """Sensor and marker truth of ``qpos(t)`` (rad), ``qvel`` (rad/s), ``qacc`` (rad/s^2), each (T, 3)
        yaw, pitch, roll, at the times ``t_s`` (seconds, (T,))."""
        t = check_timestamps(t_s, "playback times")
        arrays = [np.ascontiguousarray(a, dtype=float) for a in (qpos, qvel, qacc)]
        for name, a in zip(("qpos", "qvel", "qacc"), arrays):
            if a.shape != (len(t), 3) or not np.isfinite(a).all():
                raise ImubenchError(f"expected finite {name} of shape ({len(t)}, 3), got {a.shape}")
        m, n = self.model, len(t)
        sdata = np.empty((n, m.nsensordata))
        all_sites = np.empty((n, m.nsite, 3))
        q_body = np.empty((n, 4))
        if self.loop is None:
            self._python_loop(*arrays, sdata, all_sites, q_body)
        else:
            parts = np.array_split(np.arange(n), len(self.data))
            jobs = [(d, p[0], p[-1] + 1) for d, p in zip(self.data, parts) if len(p)]
            run = lambda job: self._compiled(job[0], *(a[job[1] : job[2]] for a in (*arrays, sdata, all_sites, q_body)))  # noqa: E731
            if len(jobs) == 1:
                run(jobs[0])
            else:
                if self._pool is None:
                    from concurrent.futures import ThreadPoolExecutor

                    self._pool = ThreadPoolExecutor(len(self.data))
                list(self._pool.map(run, jobs))
        site_pos = {name: all_sites[:, i].copy() for name, i in self.site_ids.items()}  # the sites used, each once
        del all_sites
        sites = {}
        for s, slots in self.sensors.items():  # views of the sensor data: each value is held once
            gyr, acc, mag, quat = (sdata[:, a : a + n_] for a, n_ in slots)
            sites[s] = SiteTruth(gyr, acc, mag, quat, site_pos[s])
        markers = {mk: site_pos[mk] for mk in MARKERS}
        return Truth(t, q_body, MappingProxyType(sites), MappingProxyType(markers))

    def _compiled(self, d, qp, qv, qa, sdata, sites, quat) -> None:
        self.loop(self.model._address, d._address, d.qpos, d.qvel, d.qacc, d.sensordata, d.site_xpos, d.xquat, self.body,
                  qp, qv, qa, sdata, sites, quat)

    def _python_loop(self, qp, qv, qa, sdata, all_sites, q_body) -> None:
        import mujoco

        m, d, body = self.model, self.data[0], self.body
        for k in range(len(qp)):  # plain slice copies
            d.qpos[:] = qp[k]
            d.qvel[:] = qv[k]
            d.qacc[:] = qa[k]
            mujoco.mj_inverse(m, d)
            sdata[k] = d.sensordata
            all_sites[k] = d.site_xpos
            q_body[k] = d.xquat[body]

    def close(self) -> None:
        """Stop the threads (they also stop with the process)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


def playback(
    t_s: ArrayLike,
    qpos: ArrayLike,
    qvel: ArrayLike,
    qacc: ArrayLike,
    *,
    magnetic_uT: ArrayLike = (0.0, 20.0, -40.0),
    model: mujoco.MjModel | None = None,
) -> Truth:
    """Sensor and marker truth of the motion ``qpos(t)`` (rad), ``qvel`` (rad/s), ``qacc`` (rad/s^2):
    one :class:`Player` over all of it.

    Args:
        t_s: sample times, seconds, (T,).
        qpos, qvel, qacc: (T, 3) yaw, pitch, roll and their derivatives.
        magnetic_uT: the Earth's field in the world frame, microtesla.
        model: a loaded model (default: :func:`load_model`).
    """
    player = Player(model, magnetic_uT=magnetic_uT)
    try:
        return player(t_s, qpos, qvel, qacc)
    finally:
        player.close()
