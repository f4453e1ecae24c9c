"""One synthetic trial: motion -> 1 kHz truth -> device recordings -> a recording folder.

Randomness: each part of a trial draws from its own generator, seeded by the trial seed and
the part's name (``motion``, ``field``, ``vicon``, ``wb3.mounting``, ``wb3.clock``,
``wb3.sensors``, ``ic3.*``), so setting one part by hand does not change the others and the
same seed gives the same files, byte for byte.

The folder (docs/formats.md, "Recording folders")::

    manifest.json   the streams, for ``imubench score DIR``
    vicon.csv       Vicon Nexus CSV, markers V0-V3 in mm, Vicon clock (the reference)
    wb3.can.csv     WB-3 CAN log as it comes off the bus (python-can CSV, the WB-3 DBC): raw
                    gyro/accelerometer/magnetometer counts and the on-board EKF attitude, WB-3
                    clock (wb3.imu.csv, a raw IMU CSV, when the trial changes the WB-3's ADCs)
    ic3.ic3.csv     InertiaCube3 log: host time + yaw, pitch, roll in degrees
    truth.json      per device q_world, q_body, offset_s, drift_ppm; field; settings
    truth.h5        the 1 kHz truth arrays (HDF5)
"""

from __future__ import annotations

import math
import os
import zlib
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import closing
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from imubench import __version__
from imubench.core import earth
from imubench.core import rotations as rot
from imubench.core.errors import ImubenchError
from imubench.core.latency import SensorLatency
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries
from imubench.io import ic3_log, imu_csv, vicon_csv
from imubench.io.manifest import NAME as MANIFEST
from imubench.io.manifest import write_manifest
from imubench.io.parallel import in_child, worth_forking
from imubench.io.results import new_folder, write_json
from imubench.io.truth import ARRAYS_FILE, TRUTH_FILE, TRUTH_SCHEMA, TRUTH_SCHEMA_VERSION, truth_arrays_writer, write_truth_arrays
from imubench.sim import devices
from imubench.sim.motion import JointMotion
from imubench.sim.playback import MARKERS, SENSOR_SITES, Player, SiteTruth, Truth, load_model
from imubench.sim.trial import RANDOM, Trial

FILES = {"vicon": "vicon.csv", "wb3": "wb3.can.csv", "wb3_imu": "wb3.imu.csv", "ic3": "ic3.ic3.csv", "truth": TRUTH_FILE, "arrays": ARRAYS_FILE}
DEVICES = ("wb3", "ic3")


def rng_for(seed: int, part: str) -> np.random.Generator:
    """The generator of one part of a trial (independent of every other part's)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(part.encode())]))


@dataclass(frozen=True)
class Simulation:
    """A simulated trial: the truth, the recordings and what relates them.

    Attributes:
        trial, seed: what was simulated.
        truth: the 1 kHz truth (L-frame attitude ``q_world_lframe``, sensor sites, markers); None
            where it went straight to a folder (:func:`write_trial`).
        north_heading_rad: magnetic north in the physical (level) world (from +x towards +y); the Vicon world's
            where the trial's ``vicon.tilt_deg`` is zero.
        field_world_uT: the Earth's field in the Vicon world (turned with it where ``vicon.tilt_deg`` tilts it).
        vicon: marker recording (reference clock).
        wb3: raw WB-3 recording (WB-3 clock, WB-3 frame).
        ic3: InertiaCube3 attitude (host clock, ``q_ned_ic3``).
        devices: device name -> :class:`~imubench.sim.devices.DeviceTruth`.
        vicon_info: what was done to the markers (``filled_spans_s``, ``swapped_spans_s``: Vicon time).
    """

    trial: Trial
    seed: int
    truth: Truth | None
    north_heading_rad: float
    field_world_uT: np.ndarray
    vicon: MarkerSeries
    wb3: ImuSeries
    ic3: AttitudeSeries
    devices: MappingProxyType
    vicon_info: MappingProxyType

    def declared_latency(self) -> dict[str, SensorLatency]:
        """What a lab would declare from the datasheets (``latency_s`` in the manifest): the WB-3 sensors'
        low-pass group delays, as the truth records them. The InertiaCube3 gives no raw data."""
        d = self.devices["wb3"].info
        return {"wb3": SensorLatency(tuple(d["lowpass_delay_gyro_s"]), d["lowpass_delay_acc_s"], d["lowpass_delay_mag_s"])}

    def truth_document(self) -> dict[str, Any]:
        """The content of ``truth.json``."""
        field = self.trial.config["field"]
        devs = {}
        for name, d in self.devices.items():
            offset, drift = d.clock.to_reference()
            devs[name] = {
                "earth": d.earth,
                "q_world_wxyz": d.q_world.tolist(),
                "q_body_wxyz": d.q_body.tolist(),
                "offset_s": offset,
                "drift_ppm": drift,
                "clock": {"offset_s": d.clock.offset_s, "drift_ppm": d.clock.drift_ppm, "jitter_s": d.clock.jitter_s},
                **dict(d.info),
            }
        return {
            "schema": TRUTH_SCHEMA,
            "schema_version": TRUTH_SCHEMA_VERSION,
            "created_by": f"imubench {__version__}",
            "trial": self.trial.name,
            "description": self.trial.description,
            "seed": self.seed,
            "duration_s": self.trial.duration_s,
            "model": {
                "q_ref": "q_world * q_dev(t_dev) * q_body",
                "t_ref": "offset_s + (1 + drift_ppm * 1e-6) * t_dev",
                "q_world": "rotates the device's earth-frame coordinates into the Vicon world",
                "q_body": "rotates L-frame coordinates into the device frame",
                "clock": "the device stamps a sample taken at Vicon time t with clock.offset_s + (1 + clock.drift_ppm * 1e-6) * t + jitter",
            },
            "reference": {"frame": "vicon_world", "body": "lframe", "clock": "vicon", "rate_hz": self.trial.config["vicon"]["rate_hz"],
                          **dict(self.vicon_info)},
            "field": {
                "strength_uT": field["strength_uT"],
                "inclination_deg": field["inclination_deg"],
                "north_heading_deg": math.degrees(self.north_heading_rad),
                "world_uT": self.field_world_uT.tolist(),
            },
            "earth_frames_wxyz": {c: rot.multiply(rot.conjugate(devices.q_tilt(self.trial.config["vicon"]["tilt_deg"])),
                                                  earth.q_world_earth(c, self.north_heading_rad)).tolist() for c in earth.CONVENTIONS},
            "devices": devs,
            "arrays": FILES["arrays"],
            "settings": dict(self.trial.config),
        }


#: mu_0 / (4 pi) in microtesla metres per ampere: a dipole of m A m^2 at r metres gives about 0.1 m / r^3 uT.
DIPOLE_UT_M_A = 0.1


def magnet_field(truth: Truth, magnet: Mapping[str, Any]) -> Truth:
    """``truth`` with the field of a magnet fixed in the room (a point dipole, ``moment_A_m2`` at ``position_m``
    in the Vicon world) added to every site's magnetometer truth (site frame): it varies with where the
    site is. A zero moment changes nothing."""
    m = np.asarray(magnet["moment_A_m2"], dtype=float)
    if not m.any():
        return truth
    sites = {}
    for name, site in truth.sites.items():
        r = site.pos_m - np.asarray(magnet["position_m"], dtype=float)
        dist = np.linalg.norm(r, axis=1, keepdims=True)
        u = r / dist
        b_world = DIPOLE_UT_M_A * (3.0 * u * (u @ m)[:, None] - m) / dist**3
        b_site = np.einsum("nji,nj->ni", rot.to_matrix(site.q_world_site), b_world)  # world -> site: R^T b
        sites[name] = replace(site, mag_uT=site.mag_uT + b_site)
    return replace(truth, sites=MappingProxyType(sites))


def carried(truth: Truth, slide: JointMotion | None) -> Truth:
    """``truth`` with the whole L-frame carried along ``slide`` (its positions, velocities and accelerations in the Vicon
    world, metres; ``x, y, z`` for joints): every site and marker moved with it, each accelerometer's specific force
    given the carried acceleration in its own frame. Rotations, and so the gyros, are untouched; a magnet in the room
    (:func:`magnet_field`, after this) sees the sites where they now are."""
    if slide is None:
        return truth
    p, _, a = slide(truth.t_s)
    sites = {name: replace(site, pos_m=site.pos_m + p, acc_m_s2=site.acc_m_s2 + np.einsum("nji,nj->ni", rot.to_matrix(site.q_world_site), a))
             for name, site in truth.sites.items()}
    return replace(truth, sites=MappingProxyType(sites), markers_m=MappingProxyType({m: v + p for m, v in truth.markers_m.items()}))


def _tau(f_hz: float) -> float:
    return 1.0 / (2.0 * math.pi * f_hz)


#: Truth samples played and recorded at a time (16 s at 1 kHz, 7 MB of truth): memory stays flat
#: with the trial's length, and arrays this size are reused by the allocator rather than faulted in anew.
STRETCH = 16384

#: MjData playing each stretch at once: the playback is the longest of the three jobs (``bench/hour.py``).
PLAYBACK_THREADS = 2


def _run(trial: Trial, seed: int, keep: Callable[[int, Mapping[str, np.ndarray]], None], *, stretch: int = STRETCH) -> Simulation:
    """Simulate ``trial``, playing the truth ``stretch`` samples at a time (consecutive stretches share
    a sample) into the devices and into ``keep(i0, arrays)``; the result has no ``truth``."""
    if not isinstance(seed, int) or seed < 0:
        raise ImubenchError(f"the seed must be a non-negative integer, got {seed!r}")
    cfg = trial.config
    grid = devices.Grid(cfg["truth_rate_hz"], _truth_samples(trial))
    motion = JointMotion(dict(trial.profiles), initial_rad=trial.initial_rad, active_s=trial.active_s, rng=rng_for(seed, "motion"))
    slide = JointMotion(dict(trial.translation), initial_rad=(0.0, 0.0, 0.0), active_s=trial.active_s, rng=rng_for(seed, "translation"),
                        joints=("x", "y", "z")) if trial.translation else None
    field = cfg["field"]
    heading_draw = rng_for(seed, "field").uniform(0.0, 2 * math.pi)
    heading = heading_draw if field["north_heading_deg"] == RANDOM else math.radians(field["north_heading_deg"])
    b_world = earth.field_world_uT(field["strength_uT"], math.radians(field["inclination_deg"]), heading)

    dev_truth = {}
    for name in DEVICES:
        dcfg = cfg[name]
        q_body = devices.draw_mounting(dcfg["mounting"], rng_for(seed, f"{name}.mounting"), name)
        clock = devices.draw_clock(dcfg["clock"], cfg["clock"], rng_for(seed, f"{name}.clock"))
        dev_truth[name] = (q_body, clock)
    recorders: dict[str, devices.Recorder] = {
        "vicon": devices.Vicon(grid, list(MARKERS), cfg["vicon"], trial.duration_s, rng_for(seed, "vicon")),
        "wb3": devices.Wb3(grid, cfg["wb3"], trial.duration_s, *dev_truth["wb3"], rng_for(seed, "wb3.sensors")),
        "ic3": devices.Ic3(grid, cfg["ic3"], trial.duration_s, *dev_truth["ic3"], rng_for(seed, "ic3.sensors")),
    }
    # the next stretch is played (by two threads: the compiled playback releases the GIL) and the last one
    # kept (h5py releases it while it writes) while the devices record this one
    player = Player(load_model(), magnetic_uT=b_world, threads=PLAYBACK_THREADS)
    step = max(1, int(stretch) - 1)
    starts = range(0, max(grid.n - 1, 1), step)

    def play(i0: int) -> Future[Truth]:
        t = np.arange(i0, min(i0 + step, grid.n - 1) + 1) / grid.rate_hz
        return ahead.submit(player, t, *motion(t))

    # the player's threads end last, so that the files can be written by a forked process (io.parallel.can_fork)
    with closing(player), ThreadPoolExecutor(1, thread_name_prefix="imubench-playback") as ahead, \
            ThreadPoolExecutor(1, thread_name_prefix="imubench-truth") as behind:
        pending, kept = play(starts[0]), None
        for k, i0 in enumerate(starts):
            truth = magnet_field(carried(pending.result(), slide), field["magnet"])
            if k + 1 < len(starts):
                pending = play(starts[k + 1])
            if kept is not None:
                kept.result()  # one stretch in writing at a time: memory stays at a few stretches
            kept = behind.submit(keep, i0, _truth_arrays(truth))
            for recorder in recorders.values():
                recorder.feed(i0, truth)
        if kept is not None:
            kept.result()

    vicon, vicon_info = recorders["vicon"].finish()
    wb3, wb3_bias = recorders["wb3"].finish()
    ic3, ic3_info = recorders["ic3"].finish()
    w = cfg["wb3"]
    delay = {  # low-frequency group delay of the first-order filters, 1 / (2 pi f) each
        "lowpass_delay_gyro_s": [_tau(bw) + _tau(w["gyro_rc_hz"]) for bw in w["gyro_bandwidth_hz"]],
        "lowpass_delay_acc_s": _tau(w["acc_bandwidth_hz"]),
        "lowpass_delay_mag_s": _tau(w["mag_bandwidth_hz"]),
        **wb3_bias,
    }
    infos = {"wb3": delay, "ic3": ic3_info}
    # a device's earth frame is level; the Vicon world may not be (vicon.tilt_deg): q_vicon_earth = q_tilt* q_physical_earth
    q_vicon_physical = rot.conjugate(devices.q_tilt(cfg["vicon"]["tilt_deg"]))
    truths = {
        name: devices.DeviceTruth(qb, rot.multiply(q_vicon_physical, earth.q_world_earth(cfg[name]["earth"], heading)), cfg[name]["earth"], ck,
                                  MappingProxyType(infos[name]))
        for name, (qb, ck) in dev_truth.items()
    }
    return Simulation(trial, seed, None, heading, rot.rotate(q_vicon_physical, b_world), vicon, wb3, ic3, MappingProxyType(truths),
                      MappingProxyType(vicon_info))


def _truth_samples(trial: Trial) -> int:
    return int(round(trial.duration_s * trial.config["truth_rate_hz"])) + 1


def simulate(trial: Trial, seed: int = 0, *, stretch: int = STRETCH) -> Simulation:
    """Simulate ``trial`` with ``seed``: the truth, held whole, and every device's recording
    (:func:`write_trial` writes a trial without holding its truth). ``stretch``: truth samples
    played at a time, which changes nothing in the result."""
    arrays: dict[str, np.ndarray] = {}
    n = _truth_samples(trial)

    def keep(i0: int, stretch_arrays: Mapping[str, np.ndarray]) -> None:
        for name, data in stretch_arrays.items():
            if name not in arrays:
                arrays[name] = np.empty((n, *data.shape[1:]), dtype=data.dtype)
            arrays[name][i0 : i0 + len(data)] = data

    sim = _run(trial, seed, keep, stretch=stretch)
    return replace(sim, truth=_truth_of(arrays))


_SITE_FIELDS = {"gyr_rad_s": "gyr_rad_s", "acc_m_s2": "acc_m_s2", "mag_uT": "mag_uT", "q_world_site_wxyz": "q_world_site", "pos_m": "pos_m"}


def _truth_arrays(truth: Truth) -> dict[str, np.ndarray]:
    """The arrays of ``truth`` by their truth.h5 path."""
    arrays = {"t_s": truth.t_s, "q_world_lframe_wxyz": truth.q_world_lframe}
    for name, s in truth.sites.items():
        for key, field in _SITE_FIELDS.items():
            arrays[f"sites/{name}/{key}"] = getattr(s, field)
    arrays.update({f"markers_m/{name}": data for name, data in truth.markers_m.items()})
    return arrays


def _truth_of(arrays: Mapping[str, np.ndarray]) -> Truth:
    """The :class:`Truth` of arrays named as :func:`_truth_arrays` names them."""
    sites = {s: SiteTruth(**{field: arrays[f"sites/{s}/{key}"] for key, field in _SITE_FIELDS.items()}) for s in SENSOR_SITES}
    markers = {m: arrays[f"markers_m/{m}"] for m in MARKERS}
    return Truth(arrays["t_s"], arrays["q_world_lframe_wxyz"], MappingProxyType(sites), MappingProxyType(markers))


def _write_wb3(sim: Simulation, out: Path) -> str:
    """Write the WB-3 as it goes on the wire: a CAN log through the WB-3 DBC, with the on-board
    EKF's attitude (the ``wb3`` estimator at its defaults). A trial that changes the WB-3's ADCs
    (bits or ranges) cannot be sent with that DBC: it gets a raw IMU CSV. Returns the stream spec."""
    from imubench.estimators import estimate
    from imubench.io import can_log
    from imubench.io import wb3_protocol as protocol

    w = sim.trial.config["wb3"]
    ranges = {"gyr": np.radians(w["gyro_range_deg_s"]), "acc": np.full(3, w["acc_range_m_s2"]), "mag": np.full(3, w["mag_range_uT"])}
    on_the_wire = w["rate_hz"] == protocol.RATE_HZ and all(
        protocol.triads()[k].max_raw == 2 ** int(w["bits"]) - 1 and np.allclose(protocol.full_scale(k), v, rtol=1e-12, atol=0)
        for k, v in ranges.items()
    )
    if not on_the_wire:
        imu_csv.write(sim.wb3, out / FILES["wb3_imu"])
        return FILES["wb3_imu"]
    can_log.write(sim.wb3, out / FILES["wb3"], attitude=estimate(sim.wb3, "wb3"))
    return f"{FILES['wb3']}#{can_log.STREAM}"


def write_folder(sim: Simulation, out: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Write ``sim`` (with its truth) as a recording folder ``out``.

    The folder is written whole into a temporary folder beside it and swapped in when complete,
    so a killed run leaves the old folder or nothing. An existing non-empty folder needs
    ``overwrite`` and is replaced only if it is a recording folder (it has a manifest.json).
    """
    if sim.truth is None:
        raise ImubenchError("this simulation's truth went to a folder already (write_trial): simulate() it to write it again")
    final = Path(out)
    with new_folder(final, overwrite=overwrite, marker=MANIFEST) as folder:
        write_truth_arrays(_truth_arrays(sim.truth), folder / FILES["arrays"])
        _write_files(sim, folder)
    return final


def write_trial(trial: Trial, seed: int, out: str | os.PathLike[str], *, overwrite: bool = False, stretch: int = STRETCH) -> Path:
    """Simulate ``trial`` with ``seed`` straight into the recording folder ``out``, with the bytes
    :func:`write_folder` writes, the truth going to truth.h5 a stretch at a time, so memory stays
    flat with the trial's length. The folder is made as :func:`write_folder` makes it."""
    final = Path(out)
    with new_folder(final, overwrite=overwrite, marker=MANIFEST) as folder:
        with truth_arrays_writer(folder / FILES["arrays"], _truth_samples(trial)) as keep:
            sim = _run(trial, seed, keep, stretch=stretch)
        _write_files(sim, folder)
    return final


def _write_files(sim: Simulation, out: Path) -> None:
    """Everything in the folder but truth.h5 (the Vicon CSV written by a second process where it can be)."""
    vicon = _elsewhere(len(sim.vicon), vicon_csv.write, sim.vicon, out / FILES["vicon"], rate_hz=sim.trial.config["vicon"]["rate_hz"])
    try:
        wb3_spec = _write_wb3(sim, out)
        ic3_log.write(sim.ic3, out / FILES["ic3"])
    finally:
        vicon()
    write_json(sim.truth_document(), out / FILES["truth"])
    write_manifest(
        out,
        FILES["vicon"],
        {"wb3": (wb3_spec, "raw-imu"), "ic3": (FILES["ic3"], "attitude")},
        truth=FILES["truth"],
        metadata={"created_by": f"imubench {__version__} simulate", "trial": sim.trial.name, "seed": sim.seed},
        latency_s=sim.declared_latency(),
    )


def _elsewhere(rows: int, job: Callable[..., None], *args: Any, **kwargs: Any) -> Callable[[], None]:
    """Start ``job(*args, **kwargs)``, which writes ``rows`` rows, in a forked process (:func:`imubench.io.parallel.in_child`)
    and return what waits for it; a job not worth a process (:func:`imubench.io.parallel.worth_forking`) runs here
    and now. A long trial's Vicon CSV is then written while the WB-3's log is."""
    if not worth_forking(rows):
        job(*args, **kwargs)
        return lambda: None
    return in_child(lambda: job(*args, **kwargs), what=f"writing {args[1] if len(args) > 1 else 'a file'}")
