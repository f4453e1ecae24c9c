"""From files to the series that scoring needs (the I/O side of ``imubench score``).

A reference is an attitude stream, or marker trajectories turned into the L-frame
attitude by :mod:`imubench.markers`; a device is an attitude stream (a raw IMU stream
must go through an estimator first: ``imubench estimate``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from imubench import io, markers
from imubench.core.errors import ImubenchError
from imubench.core.series import AttitudeSeries, ImuSeries, MarkerSeries, Recording

MARKER_METHODS = ("fit", "three")
DEFAULT_MARKERS = ("V0", "V3", "V2")  # origin, x arm, y arm (the paper's L-frame)


@dataclass(frozen=True)
class Loaded:
    """An attitude series and what must travel with results made from it."""

    series: AttitudeSeries
    attribution: tuple[str, ...] = ()


def _attribution(recording: Recording) -> tuple[str, ...]:
    text = recording.metadata.get("attribution")
    return (str(text),) if text else ()


def markers_to_attitude(
    trajectories: MarkerSeries, *, method: str = "fit", names: Sequence[str] = DEFAULT_MARKERS
) -> AttitudeSeries:
    """``q_world_lframe`` from markers: ``"fit"`` (all markers, least squares) or ``"three"`` (eq. 1-3)."""
    if len(names) != 3:
        raise ImubenchError(f"expected three marker names ORIGIN,X_ARM,Y_ARM, got {list(names)}")
    origin, x_arm, y_arm = names
    if method == "three":
        return markers.three_marker_attitude(trajectories, origin=origin, x_arm=x_arm, y_arm=y_arm)
    if method == "fit":
        return markers.fit_attitude(trajectories, reference_markers=(origin, x_arm, y_arm))
    raise ImubenchError(f"unknown marker method {method!r}: expected one of {list(MARKER_METHODS)}")


def load_reference(spec: str, *, marker_method: str = "fit", marker_names: Sequence[str] = DEFAULT_MARKERS) -> Loaded:
    """The reference attitude in ``FILE`` or ``FILE#STREAM`` (an attitude stream, or markers)."""
    path, stream = io.split_stream(spec)
    recording = io.read(path)
    named = recording.streams.get(stream) if stream else None
    wants_markers = isinstance(named, MarkerSeries) or (stream is None and not recording.of_type(AttitudeSeries))
    series = recording.pick(MarkerSeries if wants_markers else AttitudeSeries, stream)
    if isinstance(series, MarkerSeries):
        series = markers_to_attitude(series, method=marker_method, names=marker_names)
    return Loaded(series, _attribution(recording))


def load_device(spec: str) -> Loaded:
    """The device attitude in ``FILE`` or ``FILE#STREAM``."""
    return load_device_or_estimate(spec)[0]


def load_device_or_estimate(spec: str, estimator: str | None = None, params: dict | None = None) -> tuple[Loaded, ImuSeries | None]:
    """The device attitude in ``FILE`` or ``FILE#STREAM``; with ``estimator``, a raw IMU stream runs
    through it first. Returns the attitude and the raw IMU stream it came from (or None)."""
    from imubench import estimators

    path, stream = io.split_stream(spec)
    recording = io.read(path)
    named = recording.streams.get(stream) if stream else None
    # without a stream name, a file holding raw IMU data and an attitude (a WB-3 CAN log with its on-board attitude)
    # gives the raw data when an estimator is named, its attitude otherwise
    unnamed_raw = stream is None and bool(recording.of_type(ImuSeries)) and (estimator is not None or not recording.of_type(AttitudeSeries))
    raw = isinstance(named, ImuSeries) or unnamed_raw
    if raw and estimator is not None:
        imu = recording.pick(ImuSeries, stream)
        return Loaded(estimators.estimate(imu, estimator, **(params or {})), _attribution(recording)), imu
    if raw and stream is None:
        raise ImubenchError(
            "this file holds raw IMU data, not an attitude: run `imubench estimate FILE --filter NAME --out OUT.csv`"
            " and score OUT.csv (or pass --filter NAME)",
            source=path,
        )
    return Loaded(recording.pick(AttitudeSeries, stream), _attribution(recording)), None


def load_imu(spec: str) -> tuple[ImuSeries, tuple[str, ...]]:
    """The raw IMU stream in ``FILE`` or ``FILE#STREAM`` and its attribution."""
    path, stream = io.split_stream(spec)
    recording = io.read(path)
    return recording.pick(ImuSeries, stream), _attribution(recording)


@dataclass(frozen=True)
class LoadedFolder:
    """A recording folder, ready to score.

    Attributes:
        reference: the reference attitude.
        devices: device name -> its attitude (raw-IMU devices after the estimator).
        truth: the ``truth.json`` document of a synthetic recording, else None.
        skipped: raw-IMU devices left out because no estimator was named.
        attribution: data attributions of every stream used.
        raw: raw-IMU device name -> its raw data (for the gyro route of the alignment).
    """

    reference: Loaded
    devices: dict[str, Loaded]
    truth: dict | None
    skipped: tuple[str, ...]
    attribution: tuple[str, ...]
    raw: dict[str, ImuSeries] | None = None


def load_folder(
    folder: str,
    *,
    estimator: str | None = None,
    params: dict | None = None,
    marker_method: str = "fit",
    marker_names: Sequence[str] = DEFAULT_MARKERS,
) -> LoadedFolder:
    """The streams that ``folder/manifest.json`` lists; raw-IMU devices go through ``estimator``."""
    from imubench.io.manifest import read_manifest
    from imubench.io.truth import read_truth

    manifest = read_manifest(folder)
    reference = load_reference(manifest.reference, marker_method=marker_method, marker_names=marker_names)
    devices, skipped, raw = {}, [], {}
    attribution = list(reference.attribution)
    for name, (spec, kind) in manifest.devices.items():
        if kind == "raw-imu":
            if estimator is None:
                skipped.append(name)
                continue
            loaded, raw[name] = load_device_or_estimate(spec, estimator, params)
            if raw[name] is None:
                raise ImubenchError(f"the manifest lists device {name!r} as raw-imu, but the file holds no raw IMU stream", source=spec)
        else:
            loaded = load_device(spec)
        devices[name] = loaded
        attribution += [a for a in loaded.attribution if a not in attribution]
    if not devices:
        raise ImubenchError(f"every device here is raw IMU ({', '.join(skipped)}): pass --filter NAME to run an estimator", source=folder)
    truth = read_truth(manifest.truth) if manifest.truth is not None else None
    return LoadedFolder(reference, devices, truth, tuple(skipped), tuple(attribution), raw)
