"""From files to a :class:`~imubench.pipeline.evaluation.Session` (the I/O side of the evaluation path).

A reference is an attitude stream, or marker trajectories turned into the L-frame attitude
by :func:`imubench.core.markers.to_attitude`; a device is an attitude stream or a raw IMU stream
(which :func:`imubench.pipeline.evaluation.evaluate` runs through an estimator). :func:`load_session`
reads a recording folder (its ``manifest.json``), files named one by one, or both.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from imubench import io
from imubench.core import markers
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries, Recording, magnetometer_units
from imubench.core.stages import Stages
from imubench.health import Finding
from imubench.io import broad
from imubench.pipeline.session import Session
from imubench.sync import Alignment
from imubench.sync.rig import Rig


@dataclass(frozen=True)
class Loaded:
    """A series and what must travel with results made from it."""

    series: AttitudeSeries | ImuSeries
    attribution: tuple[str, ...] = ()
    findings: tuple[dict[str, str], ...] = ()


def _attribution(recording: Recording) -> tuple[str, ...]:
    text = recording.metadata.get("attribution")
    return (str(text),) if text else ()


def _loaded(series: AttitudeSeries | ImuSeries, recording: Recording) -> Loaded:
    """``series`` of ``recording`` with what travels with it: attribution, and the file's own health findings
    (those of its streams, where a finding names them)."""
    names = {name for name, s in recording.streams.items() if s is series}
    findings = tuple(f for f in recording.metadata.get("findings", ()) if "streams" not in f or names & set(f["streams"]))
    return Loaded(series, _attribution(recording), findings)


#: Names for the known delays of a dataset's reference stream, seconds.
KNOWN_DELAYS = {"broad": broad.OPTICAL_DELAY_S}


def reference_delay(value: str | float) -> float:
    """A reference delay in seconds: a number, or a name of :data:`KNOWN_DELAYS` (``broad``: 1/240 s)."""
    if isinstance(value, str) and value.strip().lower() in KNOWN_DELAYS:
        return KNOWN_DELAYS[value.strip().lower()]
    try:
        delay = float(value)
    except (TypeError, ValueError):
        raise ImubenchError(f"the reference delay: expected seconds or one of {sorted(KNOWN_DELAYS)}, got {value!r}",
                            option="reference_delay_s") from None
    if not (math.isfinite(delay) and abs(delay) < 10.0):
        raise ImubenchError(f"the reference delay: expected a finite delay under 10 s, got {value!r}", option="reference_delay_s")
    return delay


def delayed(reference: AttitudeSeries, delay_s: float) -> AttitudeSeries:
    """``reference`` with ``delay_s`` seconds added to every stamp (its samples happened that much later
    than stamped)."""
    if delay_s == 0.0:
        return reference
    return dataclasses.replace(reference, t_s=reference.t_s + delay_s, gap_t_s=reference.gap_t_s + delay_s)


def load_reference(spec: str, *, marker_method: str = "fit", marker_names: Sequence[str] = markers.DEFAULT_MARKERS,
                   stages: Stages | None = None) -> Loaded:
    """The reference attitude in ``FILE`` or ``FILE#STREAM`` (an attitude stream, or markers); ``stages`` times the
    reading (``read reference``) and the marker fit (``markers``)."""
    stages = stages or Stages()
    def kind(recording: Recording, stream: str | None) -> type:  # markers where named so, or where no attitude is there
        named = recording.streams.get(stream) if stream else None
        wants_markers = isinstance(named, MarkerSeries) or (stream is None and not recording.of_type(AttitudeSeries))
        return MarkerSeries if wants_markers else AttitudeSeries

    with stages("read reference"):
        series, recording = io.read_stream(spec, kind)
    if isinstance(series, MarkerSeries):
        with stages("markers"):
            series = markers.to_attitude(series, method=marker_method, names=marker_names)
    return _loaded(series, recording)


def load_device(spec: str, *, raw: bool = False, mag_units: str | None = None) -> Loaded:
    """The device in ``FILE`` or ``FILE#STREAM``: its attitude, or with ``raw`` its raw IMU stream
    where it has one (a WB-3 CAN log holds both: the raw data with ``raw``, the on-board attitude
    without). A file of raw IMU data alone, without ``raw``, is an error that says what to do.
    ``mag_units``: the raw stream's magnetometer units where the file does not say (``arbitrary``: only its
    direction is used; :func:`imubench.core.series.magnetometer_units`)."""
    def kind(recording: Recording, stream: str | None) -> type:
        named = recording.streams.get(stream) if stream else None
        unnamed_raw = stream is None and bool(recording.of_type(ImuSeries)) and (raw or not recording.of_type(AttitudeSeries))
        is_raw = isinstance(named, ImuSeries) or unnamed_raw
        if is_raw and raw:
            return ImuSeries
        if is_raw and stream is None:
            raise ImubenchError(
                "this file holds raw IMU data, not an attitude: name an estimator to run on it, or estimate its attitude "
                "first (imubench estimate) and score that",
                source=io.split_stream(spec)[0], option="estimator",
            )
        return AttitudeSeries

    with magnetometer_units(mag_units):
        return _loaded(*io.read_stream(spec, kind))


def load_imu(spec: str, *, mag_units: str | None = None) -> tuple[ImuSeries, tuple[str, ...]]:
    """The raw IMU stream in ``FILE`` or ``FILE#STREAM`` and its attribution (``mag_units`` as :func:`load_device`)."""
    with magnetometer_units(mag_units):
        imu, recording = io.read_stream(spec, ImuSeries)
    return imu, _attribution(recording)


def load_session(
    folder: str | os.PathLike[str] | None = None,
    *,
    reference: str | None = None,
    devices: Iterable[tuple[str, str]] = (),
    raw: bool = False,
    only: Sequence[str] | None = None,
    marker_method: str = "fit",
    marker_names: Sequence[str] = markers.DEFAULT_MARKERS,
    allow_outside: bool = False,
    reference_delay_s: float = 0.0,
    mag_units: str | None = None,
    meanwhile: tuple[str, Callable[[], None]] | None = None,
) -> Session:
    """A session from a recording folder, from files, or both.

    Args:
        folder: a recording folder (its ``manifest.json`` lists the reference, the devices and,
            for a simulation, the truth), or None.
        reference: a reference ``FILE[#STREAM]`` (replaces the folder's).
        devices: more devices, ``(name, FILE[#STREAM])``.
        raw: keep raw IMU data for an estimator: the folder's ``raw-imu`` devices
            are skipped without it, and a file with both raw data and an attitude gives its raw data.
        only: the folder's devices to load (default: all).
        marker_method, marker_names: how markers become the reference attitude
            (:func:`imubench.core.markers.to_attitude`).
        allow_outside: read manifest entries that point outside the folder (refused by default).
        reference_delay_s: seconds added to the reference's stamps (:func:`reference_delay`; BROAD's
            optical stream is 1/240 s early): recorded in the result's provenance.
        mag_units: every raw device's magnetometer units (``arbitrary``: direction only), over a manifest's
            ``mag_units`` and a file's own declaration (:func:`load_device`).
        meanwhile: ``(stage, job)``: what to do once the devices are read, while a second process may still be reading
            the reference (a long reference file is read, and its markers fitted, by one), e.g. set an estimator up
            (:func:`imubench.estimators.warm`); timed as ``stage``.

    The session's ``timing_s`` holds the wall time of reading each stream, the marker fit and the digests; a long
    reference's stages ran beside the devices' (``read NAME``) and ``meanwhile``'s.
    """
    stages = Stages()
    loaded: dict[str, Loaded] = {}
    specs: dict[str, str] = {}
    truth, skipped, latency = None, [], {}
    manifest = None
    if folder is not None:
        from imubench.io.manifest import read_manifest

        manifest = read_manifest(folder, allow_outside=allow_outside)
        unknown = sorted(set(only or ()) - set(manifest.devices))
        if unknown:
            raise ImubenchError(f"the folder has no device(s) {unknown}: it has {sorted(manifest.devices)}", source=folder)
    ref_spec = reference if reference is not None else manifest.reference if manifest is not None else None
    if ref_spec is None:
        raise ImubenchError("nothing to read: give a recording folder (folder) or a reference file (reference)", option="folder")
    device_specs = [spec for spec, _ in manifest.devices.values()] if manifest is not None else []
    reference_read = _reference_ahead(ref_spec, [*device_specs, *(spec for _, spec in devices)], marker_method, marker_names)
    try:
        if manifest is not None:
            for name, (spec, kind) in manifest.devices.items():
                if only is not None and name not in only:
                    continue
                if kind == "raw-imu" and not raw:
                    skipped.append(name)
                    continue
                with stages(f"read {name}"):
                    loaded[name], specs[name] = load_device(spec, raw=kind == "raw-imu", mag_units=mag_units or manifest.mag_units.get(name)), spec
                if kind == "raw-imu" and not isinstance(loaded[name].series, ImuSeries):
                    raise ImubenchError(f"the manifest lists device {name!r} as raw-imu, but the file holds no raw IMU stream", source=spec)
                if name in manifest.latency_s:
                    latency[name] = manifest.latency_s[name]
            if not loaded and not devices:
                raise ImubenchError(f"every device here is raw IMU ({', '.join(skipped)}): name an estimator to run on them", source=folder,
                                    option="estimator")
        for name, spec in devices:
            if name in loaded:
                raise ImubenchError(f"device names must be unique: {name!r} is given twice")
            with stages(f"read {name}"):
                loaded[name], specs[name] = load_device(spec, raw=raw, mag_units=mag_units), spec
        if not loaded:
            raise ImubenchError("no device to score: give devices (name, file) or a recording folder", option="devices")
        if meanwhile is not None:
            with stages(meanwhile[0]):
                meanwhile[1]()
    except BaseException as err:  # the reference's process is waited for whatever happened here
        try:
            reference_read()
        except ImubenchError:
            if isinstance(err, ImubenchError):
                raise  # a bad reference is said first, as it is read first
        raise
    ref, reference_seconds = reference_read()
    stages.seconds = {**reference_seconds, **stages.seconds}  # the reference's stages first, as they are read first
    if manifest is not None and manifest.truth is not None:
        from imubench.io.truth import read_truth

        truth = read_truth(manifest.truth)
    attribution: list[str] = []
    for item in (ref, *loaded.values()):
        attribution += [a for a in item.attribution if a not in attribution]
    findings = tuple(
        Finding(stream, f["check"], f["message"] + (f" (applied: a reference delay of {reference_delay_s:g} s)"
                                                    if f["check"] == "reference_clock" and reference_delay_s else ""),
                0, len(item.series), clock=item.series.clock)
        for stream, item in (("reference", ref), *loaded.items()) for f in item.findings
    )
    read = [ref_spec, *specs.values()]
    if manifest is not None:
        read += [str(Path(folder) / "manifest.json")] + ([str(manifest.truth)] if manifest.truth is not None else [])
    paths = list(dict.fromkeys(io.split_stream(spec)[0] for spec in read))
    with stages("digests"):
        inputs = tuple(io.describe_file(p) for p in paths)
    return Session(delayed(ref.series, reference_delay_s), {name: item.series for name, item in loaded.items()}, truth=truth,
                   attribution=tuple(attribution), skipped=tuple(skipped), latency_s=latency, findings=findings, inputs=inputs,
                   reference_delay_s=reference_delay_s, timing_s=stages.seconds)


def _reference_ahead(spec: str, device_specs: Sequence[str], marker_method: str,
                     marker_names: Sequence[str]) -> Callable[[], tuple[Loaded, dict[str, float]]]:
    """Start reading the reference ``spec`` (:func:`load_reference`) and return what gives it and its stages' seconds: in a
    forked process while the devices are read, where the file is long and no device is read from it
    (:func:`imubench.io.parallel.ahead`)."""
    from imubench.io.parallel import ahead

    def read() -> tuple[Loaded, dict[str, float]]:
        stages = Stages()
        return load_reference(spec, marker_method=marker_method, marker_names=marker_names, stages=stages), stages.seconds

    path = Path(io.split_stream(spec)[0])
    from imubench.io.files import resolved

    alone = all(resolved(io.split_stream(d)[0]) != resolved(path) for d in device_specs)  # however it is spelled
    return ahead(read, path, what=f"reading the reference {spec}", alone=alone)


def load_rig(path: str | os.PathLike[str]) -> Rig:
    """A rig calibration written by ``imubench calibrate`` (:class:`~imubench.sync.rig.Rig`)."""
    return Rig.from_dict(io.read_json(Path(path), "rig file (JSON)"), str(path))


def load_alignments(path: str | os.PathLike[str], names: Iterable[str]) -> dict[str, Alignment]:
    """The alignments of the devices ``names`` saved in a score JSON (a score's JSON)."""
    saved = Path(path)
    doc = io.read_json(saved, "score JSON")
    out = {}
    for name in names:
        entry = (doc.get("devices") or {}).get(name) if isinstance(doc, dict) else None
        if not isinstance(entry, dict) or not entry.get("alignment"):
            raise ImubenchError(f"has no alignment for device {name!r}", source=saved)
        out[name] = Alignment.from_dict(entry["alignment"], str(saved))
    return out
