"""The recording folder's manifest: ``manifest.json`` lists its streams.

A recording folder (written by ``imubench simulate``, or put together by hand for a real
session) holds one file per device and a manifest::

    {
      "schema": "imubench-recording", "schema_version": 1,
      "reference": {"file": "vicon.csv"},
      "devices": {
        "wb3": {"file": "wb3.can.csv#imu", "kind": "raw-imu",
                "latency_s": {"gyr": [0.0051, 0.0051, 0.0058], "acc": 0.0040, "mag": 0.0040}},
        "ic3": {"file": "ic3.ic3.csv", "kind": "attitude"}
      },
      "truth": "truth.json"
    }

``reference`` is the motion-capture stream (markers or an attitude); each device is an
``attitude`` stream or a ``raw-imu`` stream (run through an estimator before scoring). A
``file`` may name one stream of a multi-stream file as ``FILE#STREAM``. ``latency_s``
(optional) declares how old a raw device's samples are at their stamps (its filters' group
delay: :mod:`imubench.core.latency`); ``mag_units`` (optional, ``uT`` or ``arbitrary``) declares a raw
device's magnetometer in arbitrary units (normalised, raw counts): only its direction is used. ``truth`` (only for synthetic recordings) names the truth
file. Paths are relative to the folder.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.core.latency import parse_latency
from imubench.core.series import MAG_UNITS
from imubench.io.files import read_json, resolved
from imubench.io.results import write_json

NAME = "manifest.json"
SCHEMA = "imubench-recording"
SCHEMA_VERSION = 1
KINDS = ("attitude", "raw-imu")


@dataclass(frozen=True)
class Manifest:
    """A parsed manifest; every path is resolved against the folder.

    Attributes:
        folder: the recording folder.
        reference: the reference stream spec (``FILE`` or ``FILE#STREAM``).
        devices: device name -> (stream spec, kind).
        truth: the truth file, or None for a real recording.
        metadata: everything else in the manifest (trial, seed, creator, ...).
        latency_s: device name -> its declared sensor latency (:func:`~imubench.core.latency.parse_latency`),
            for the devices that declare one.
        mag_units: device name -> its declared magnetometer units (:data:`~imubench.core.series.MAG_UNITS`).
    """

    folder: Path
    reference: str
    devices: MappingProxyType
    truth: Path | None = None
    metadata: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    latency_s: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    mag_units: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))


def _inside(folder: Path, name: str, where: str, path: Path, allow_outside: bool) -> Path:
    target = folder / name
    if not allow_outside:
        try:
            root, resolved_target = resolved(folder), resolved(target)
        except ImubenchError as err:
            raise ImubenchError(f"{where}: {name!r} cannot be resolved: {err.message}", source=path) from None
        if resolved_target != root and root not in resolved_target.parents:
            raise ImubenchError(
                f"{where}: {name!r} is outside the recording folder; a manifest names files inside its folder"
                " (allow_outside reads it anyway)",
                source=path, option="allow_outside",
            )
    return target


def _spec(folder: Path, entry: Any, where: str, path: Path, allow_outside: bool) -> str:
    if not isinstance(entry, dict) or not isinstance(entry.get("file"), str) or not entry["file"]:
        raise ImubenchError(f"{where}: expected an object with a \"file\"", source=path)
    from imubench.io import split_stream

    file, _ = split_stream(entry["file"])
    _inside(folder, file, f"{where}.file", path, allow_outside)
    return str(folder / entry["file"])


def read_manifest(folder: str | os.PathLike[str], *, allow_outside: bool = False) -> Manifest:
    """The manifest of ``folder`` (or of the folder of a ``manifest.json`` path).

    The files it names must lie inside ``folder`` (after resolving ``..`` and symlinks),
    unless ``allow_outside``."""
    folder = Path(folder)
    if folder.name == NAME:
        folder = folder.parent
    path = folder / NAME
    if not path.is_file():
        raise ImubenchError(f"no {NAME} in this folder: is it a recording folder (see docs/formats.md)?", source=folder)
    doc = read_json(path, "JSON manifest")
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise ImubenchError(f"expected \"schema\": \"{SCHEMA}\"", source=path)
    if doc.get("schema_version") != SCHEMA_VERSION:
        raise ImubenchError(f"schema_version {doc.get('schema_version')!r} is not {SCHEMA_VERSION}", source=path)
    reference = _spec(folder, doc.get("reference"), "reference", path, allow_outside)
    devices_doc = doc.get("devices")
    if not isinstance(devices_doc, dict) or not devices_doc:
        raise ImubenchError("expected \"devices\": an object with at least one device", source=path)
    devices, latency, mag_units = {}, {}, {}
    for name, entry in devices_doc.items():
        spec = _spec(folder, entry, f"devices.{name}", path, allow_outside)
        kind = entry.get("kind", "attitude")
        if kind not in KINDS:
            raise ImubenchError(f"devices.{name}.kind: expected one of {KINDS}, got {kind!r}", source=path)
        unknown = set(entry) - {"file", "kind", "latency_s", "mag_units"}
        if unknown:
            raise ImubenchError(f"devices.{name}: unknown keys {sorted(unknown)} (known: file, kind, latency_s, mag_units)", source=path)
        if "mag_units" in entry:
            if entry["mag_units"] not in MAG_UNITS or kind != "raw-imu":
                raise ImubenchError(f"devices.{name}.mag_units: expected one of {', '.join(MAG_UNITS)} on a raw-imu device, "
                                    f"got {entry['mag_units']!r}" + ("" if kind == "raw-imu" else f" on a {kind} device"), source=path)
            mag_units[name] = entry["mag_units"]
        devices[name] = (spec, kind)
        if "latency_s" in entry:
            try:
                latency[name] = parse_latency(entry["latency_s"], f"devices.{name}.latency_s")
            except ImubenchError as err:
                raise err.located(source=path) from None
    truth = doc.get("truth")
    if truth is not None and not isinstance(truth, str):
        raise ImubenchError(f"truth: expected a file name, got {truth!r}", source=path)
    if truth is not None:
        _inside(folder, truth, "truth", path, allow_outside)
    rest = {k: v for k, v in doc.items() if k not in ("schema", "schema_version", "reference", "devices", "truth")}
    return Manifest(
        folder, reference, MappingProxyType(devices), folder / truth if truth else None, MappingProxyType(rest), MappingProxyType(latency),
        MappingProxyType(mag_units),
    )


def write_manifest(
    folder: str | os.PathLike[str],
    reference: str,
    devices: dict[str, tuple[str, str]],
    *,
    truth: str | None = None,
    metadata: dict[str, Any] | None = None,
    latency_s: Mapping[str, Any] | None = None,
    overwrite: bool = False,
) -> Path:
    """Write ``folder/manifest.json``; ``devices`` maps a name to (file, kind), files relative to ``folder``;
    ``latency_s`` maps a device name to its declared sensor latency."""
    doc: dict[str, Any] = {"schema": SCHEMA, "schema_version": SCHEMA_VERSION, **(metadata or {})}
    doc["reference"] = {"file": reference}
    doc["devices"] = {name: {"file": f, "kind": kind} for name, (f, kind) in devices.items()}
    for name, value in (latency_s or {}).items():
        doc["devices"][name]["latency_s"] = parse_latency(value, f"devices.{name}.latency_s").as_dict()
    if truth is not None:
        doc["truth"] = truth
    path = Path(folder) / NAME
    write_json(doc, path, overwrite=overwrite)
    return path
