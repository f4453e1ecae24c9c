"""A recording ready to evaluate: the reference attitude, each device (raw IMU or attitude), the truth of a
simulation, and what the readers found (pure numpy; :mod:`imubench.pipeline.loading` reads one from files)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from imubench.core import markers
from imubench.core.latency import SensorLatency
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.health import Finding


@dataclass(frozen=True)
class Session:
    """One recording, ready to evaluate.

    Attributes:
        reference: the reference attitude ``q_refworld_refbody`` (e.g. Vicon world <- L-frame),
            the time base of the score.
        devices: device name -> its recording: an :class:`AttitudeSeries` (``q_devearth_dev``,
            device clock) or a raw :class:`ImuSeries` (device clock and frame) that an
            estimator turns into one.
        truth: the ``truth.json`` document of a simulated recording, else None.
        attribution: data attributions that must travel with results made from it.
        skipped: devices of the recording that were left out (raw IMU with no estimator named).
        latency_s: device name -> its declared sensor latency (a :class:`imubench.core.latency.SensorLatency`),
            for the raw devices that declare one.
        findings: what the readers found wrong with the files themselves (a file cut short, angles
            that look like radians: :class:`~imubench.health.Finding`); :func:`evaluate` adds the
            checks of the data.
        inputs: the files the session was read from: ``path``, ``bytes`` and ``sha256`` each
            (:func:`imubench.pipeline.loading.load_session` fills it), for the result's provenance.
        reference_delay_s: seconds that were added to the reference's stamps as read .
        timing_s: the wall time of reading it, per stage (``read NAME``, ``markers``, ``digests``), seconds.
    """

    reference: AttitudeSeries
    devices: Mapping[str, AttitudeSeries | ImuSeries]
    truth: Mapping[str, Any] | None = None
    attribution: tuple[str, ...] = ()
    skipped: tuple[str, ...] = ()
    latency_s: Mapping[str, SensorLatency] = dataclasses.field(default_factory=dict)
    findings: tuple[Finding, ...] = ()
    inputs: tuple[Mapping[str, Any], ...] = ()
    reference_delay_s: float = 0.0
    timing_s: Mapping[str, float] = dataclasses.field(default_factory=dict)

    @classmethod
    def from_simulation(cls, sim: Any, devices: Sequence[str] = ("wb3", "ic3"), *, marker_method: str = "fit") -> Session:
        """A :class:`~imubench.sim.Simulation` as a session: the Vicon markers' L-frame attitude as
        reference, the named devices (``wb3``: raw IMU; ``ic3``: the InertiaCube3's attitude), the truth."""
        return cls(
            markers.to_attitude(sim.vicon, method=marker_method),
            {name: getattr(sim, name) for name in devices},
            sim.truth_document(),
            latency_s={name: v for name, v in sim.declared_latency().items() if name in devices},
        )
