"""WB-3 driver: decoded samples from any python-can interface, surviving bus errors and lost connections.

:class:`Wb3Driver` owns the bus. It opens it through a factory (so that it can open it
again), receives frames, feeds them to the streaming :class:`~imubench.io.wb3_frames.Decoder` and
reports what happened as :class:`Event` s: a bus error (the bus is closed and reopened every
``reconnect_delay_s`` until it answers, the gap is recorded), a device that stops sending
(``silence_timeout_s`` without a frame) and starts again. Nothing raises out of
:meth:`Wb3Driver.poll` for what the wire does; bad frames are counted by the decoder.

The emulator (:class:`Wb3Emulator`) plays a recording onto a bus with the same encoder, at
real rate or faster, so the driver runs in tests on python-can's virtual bus::

    a = can.Bus(interface="virtual", channel="wb3")
    Wb3Emulator(a, imu, attitude).start()
    with Wb3Driver(lambda: can.Bus(interface="virtual", channel="wb3")) as drv:
        for msg, sample in drv.frames(duration_s=10): ...
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import can

from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries
from imubench.hwdrivers.events import Event, EventLog
from imubench.io import wb3_frames
from imubench.io import wb3_protocol as protocol

BusFactory = Callable[[], can.BusABC]


@dataclass(frozen=True)
class DriverSettings:
    """How the driver waits.

    Attributes:
        recv_timeout_s: longest single wait for a frame (also how often a stop is noticed).
        silence_timeout_s: no frame for this long -> a ``silent`` event (once per silence).
        reconnect_delay_s: wait between attempts to reopen a failed bus.
    """

    recv_timeout_s: float = 0.05
    silence_timeout_s: float = 0.5
    reconnect_delay_s: float = 0.5


def bus_factory(interface: str, channel: str, bitrate: int = protocol.BITRATE, **kwargs: Any) -> BusFactory:
    """A factory opening ``can.Bus(interface=..., channel=..., bitrate=...)`` (bitrate left out for ``virtual``)."""
    options = dict(kwargs)
    if interface != "virtual":
        options["bitrate"] = bitrate
    return lambda: can.Bus(interface=interface, channel=channel, **options)


class Wb3Driver:
    """The WB-3 on a CAN bus: frames and decoded samples, through errors and reconnects.

    Attributes:
        decoder: the protocol decoder (its ``stats`` count frames, losses, bad frames).
        events: every :class:`Event` so far.
    """

    def __init__(self, factory: BusFactory, settings: DriverSettings = DriverSettings(), *, on_event: Callable[[Event], None] | None = None) -> None:
        self._factory = factory
        self.settings = settings
        self.decoder = wb3_frames.Decoder()
        self.log = EventLog(on_event)
        self._bus: can.BusABC | None = None
        self._last_frame = time.time()
        self._silent = False
        self._lost_at: float | None = None
        self._next_attempt = 0.0
        self._failed_attempts = 0
        self._ever_connected = False

    @property
    def events(self) -> list[Event]:
        return self.log.events

    def _event(self, kind: str, detail: str = "") -> None:
        self.log.add(kind, detail)

    def _connect(self) -> bool:
        now = time.monotonic()
        if now < self._next_attempt:
            time.sleep(min(self.settings.recv_timeout_s, self._next_attempt - now))
            return False
        try:
            self._bus = self._factory()
        except (can.CanError, OSError, ValueError, ImportError) as err:
            if not self._ever_connected:  # a wrong interface or channel: say so rather than retry forever
                raise ImubenchError(f"cannot open the CAN bus: {type(err).__name__}: {err}") from None
            self._next_attempt = time.monotonic() + self.settings.reconnect_delay_s
            self._failed_attempts += 1
            if self._lost_at is None:
                self._lost_at = time.time()
            if self._failed_attempts == 1:  # once per outage; the count goes into the reconnect event
                self._event("connect-failed", f"{type(err).__name__}: {err}")
            return False
        if self._lost_at is not None:
            self._event("reconnected", f"after {time.time() - self._lost_at:.3f} s without a bus, {self._failed_attempts} failed attempts")
            self._lost_at = None
        self._failed_attempts = 0
        self._ever_connected = True
        self._last_frame = time.time()
        return True

    def open(self) -> Wb3Driver:
        """Open the bus now (an error if it cannot be opened); otherwise the first :meth:`poll` opens it."""
        if self._bus is None:
            self._next_attempt = 0.0
            self._connect()
        return self

    def _drop_bus(self, err: Exception) -> None:
        self._event("bus-error", f"{type(err).__name__}: {err}")
        self._lost_at = time.time()
        self._next_attempt = time.monotonic() + self.settings.reconnect_delay_s
        bus, self._bus = self._bus, None
        try:
            if bus is not None:
                bus.shutdown()
        except (can.CanError, OSError):
            pass

    def poll(self) -> tuple[can.Message | None, protocol.Wb3Sample | None]:
        """Wait up to ``recv_timeout_s`` for one frame: (the frame or None, the sample it closed or None)."""
        if self._bus is None and not self._connect():
            return None, None
        try:
            msg = self._bus.recv(timeout=self.settings.recv_timeout_s)
        except (can.CanError, OSError) as err:
            self._drop_bus(err)
            return None, None
        now = time.time()
        if msg is None:
            if not self._silent and now - self._last_frame > self.settings.silence_timeout_s:
                self._silent = True
                self._event("silent", f"no frame for {self.settings.silence_timeout_s} s")
            # a quiet bus: the sample in progress has all the frames it will get (a late one is counted)
            return None, self.decoder.flush()
        if self._silent:
            self._silent = False
            self._event("answering", f"first frame after {now - self._last_frame:.3f} s")
        self._last_frame = now
        sample = self.decoder.feed(
            msg.timestamp, msg.arbitration_id, bytes(msg.data), is_extended_id=msg.is_extended_id,
            is_error_frame=msg.is_error_frame, is_remote_frame=msg.is_remote_frame,
        )
        return msg, sample

    def frames(self, *, duration_s: float | None = None, stop: threading.Event | None = None) -> Iterator[tuple[can.Message | None, protocol.Wb3Sample | None]]:
        """:meth:`poll` until ``duration_s`` has passed or ``stop`` is set, yielding every result (also
        ``(None, None)`` after a quiet ``recv_timeout_s``, so a consumer can act on time); the last
        sample is flushed at the end."""
        end = None if duration_s is None else time.monotonic() + duration_s
        while not (stop is not None and stop.is_set()) and (end is None or time.monotonic() < end):
            yield self.poll()
        last = self.decoder.flush()
        if last is not None:
            yield None, last

    def close(self) -> None:
        if self._bus is not None:
            self._bus.shutdown()
            self._bus = None

    def __enter__(self) -> Wb3Driver:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class EmulatorStats:
    """What the emulator sent: samples, frames, wall time, and how late it fell behind schedule at worst."""

    samples: int = 0
    frames: int = 0
    wall_s: float = 0.0
    max_late_s: float = 0.0
    errors: list[str] = field(default_factory=list)


class Wb3Emulator:
    """Plays a WB-3 recording onto a bus with the WB-3 protocol, at real rate (``speed=1``),
    ``speed`` times faster, or as fast as possible (``speed=None``).

    Args:
        bus: where to send.
        imu: the raw stream (whole ADC counts, as the virtual lab writes it; or ``quantise``).
        attitude: the on-board attitude on the same timestamps, or None for no attitude frames.
        first_counter: the counter of ``imu``'s first sample.
    """

    def __init__(self, bus: can.BusABC, imu: ImuSeries, attitude: AttitudeSeries | None = None, *,
                 speed: float | None = 1.0, first_counter: int = 0, quantise: bool = False) -> None:
        self.bus = bus
        self.imu = imu
        self.counts = protocol.series_to_counts(imu, quantise=quantise)
        self.quat = protocol.quat_to_fields(attitude.q_wxyz) if attitude is not None else None
        self.speed = speed
        self.first_counter = first_counter
        self.stats = EmulatorStats()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def run(self) -> EmulatorStats:
        """Send every sample (blocking); returns the stats."""
        t = self.imu.t_s - self.imu.t_s[0]
        frames = wb3_frames.encode_samples(self.counts, self.quat, first_counter=self.first_counter, rate_hz=protocol.RATE_HZ)
        first = next(frames, None)  # the encoder's set-up (whole arrays to lists) happens before the clock starts
        start = time.monotonic()
        for k, sample_frames in enumerate(itertools.chain([first] if first is not None else [], frames)):
            if self._stop.is_set():
                break
            if self.speed is not None:
                due = start + t[k] / self.speed
                wait = due - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
                else:
                    self.stats.max_late_s = max(self.stats.max_late_s, -wait)
            for arbitration_id, data in sample_frames:
                try:
                    self.bus.send(can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False))
                except can.CanError as err:
                    self.stats.errors.append(f"sample {k}: {err}")
                    continue
                self.stats.frames += 1
            self.stats.samples += 1
        self.stats.wall_s = time.monotonic() - start
        return self.stats

    def start(self) -> Wb3Emulator:
        """Run in a background thread."""
        self._thread = threading.Thread(target=self.run, name="wb3-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self.join()

    def join(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)


def emulation_source(*, trial: str | None = None, seed: int = 0, path: str | None = None) -> tuple[ImuSeries, AttitudeSeries | None]:
    """What :class:`Wb3Emulator` plays: the raw stream and on-board attitude of the virtual lab's WB-3 in
    ``trial`` (with ``seed``; the attitude is the ``wb3`` estimator at its defaults, as the simulator
    writes it), or of a recorded file ``path`` (a WB-3 CAN log or raw IMU CSV: its attitude if it holds
    exactly one on the same samples, else none)."""
    if (trial is None) == (path is None):
        raise ImubenchError("expected a trial or a file to emulate, not both or neither")
    if trial is not None:
        from imubench.estimators import estimate
        from imubench.sim import load_trial, simulate

        imu = simulate(load_trial(trial), seed).wb3
        return imu, estimate(imu, "wb3")
    from imubench import io

    recording = io.read(path)
    imu = recording.pick(ImuSeries)
    found = list(recording.of_type(AttitudeSeries).values())
    return imu, found[0] if len(found) == 1 and len(found[0]) == len(imu) else None
