"""Trial definitions: TOML files in ``sim_models/trials/`` over the defaults in ``sim_models/defaults.toml``.

A trial file holds ``description``, ``duration_s``, a ``[motion]`` section (the rest
angles, the rest at the start and the end, and one profile per moving joint, see
:mod:`imubench.sim.motion`) and any default it overrides, in the default's section. An
override is checked against the default: an unknown key, or a value of another type, is an
error that names the file and the key. ``"random"`` defaults (mounting, clock offset and
drift, the north heading) accept a value instead.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any

from imubench.core.errors import ImubenchError
from imubench.sim.motion import Profile, Sines, Swings

RANDOM = "random"
_TRIAL_KEYS = {"description", "duration_s", "motion"}
_MOTION_KEYS = {"initial_deg", "rest_s"}
_JOINTS = ("yaw", "pitch", "roll")
#: The axes the whole L-frame may be carried along (Vicon world, metres): ``[motion.x]`` etc., free ``sines`` only.
TRANSLATION_AXES = ("x", "y", "z")


def _resource(name: str):
    return files("imubench.sim_models") / name


def builtin_trials() -> list[str]:
    """Names of the trials shipped in ``sim_models/trials/``."""
    return sorted(p.name[:-5] for p in _resource("trials").iterdir() if p.name.endswith(".toml"))


def _load_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ImubenchError(f"{source}: not valid TOML: {err}") from None


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _check_value(key: str, value: Any, default: Any, source: str) -> Any:
    """``value`` if it may replace ``default`` (same kind; numbers for "random"), else an error."""
    if default == RANDOM:
        ok = value == RANDOM or _is_number(value) or (isinstance(value, list) and all(_is_number(v) for v in value))
        expected = '"random", a number or a list of numbers'
    elif isinstance(default, bool) or isinstance(default, str):
        ok, expected = type(value) is type(default), type(default).__name__
    elif _is_number(default):
        ok, expected = _is_number(value), "a finite number"
    elif isinstance(default, list):
        ok = isinstance(value, list) and len(value) == len(default) and all(_is_number(v) for v in value)
        expected = f"a list of {len(default)} numbers"
    else:
        ok, expected = False, "a section"
    if not ok:
        raise ImubenchError(f"{source}: {key} = {value!r}: expected {expected} (default {default!r})")
    return float(value) if _is_number(value) and isinstance(default, float) else value


def _merge(base: dict[str, Any], override: Mapping[str, Any], source: str, prefix: str = "") -> None:
    for key, value in override.items():
        dotted = f"{prefix}{key}"
        if key not in base:
            known = ", ".join(sorted(base))
            raise ImubenchError(f"{source}: unknown key {dotted!r} (the keys here are: {known})")
        if isinstance(base[key], dict):
            if not isinstance(value, dict):
                raise ImubenchError(f"{source}: {dotted} must be a section, got {value!r}")
            _merge(base[key], value, source, dotted + ".")
        else:
            base[key] = _check_value(dotted, value, base[key], source)


def _range(spec: Mapping[str, Any], key: str, where: str, *, positive: bool = True) -> tuple[float, float]:
    v = spec.get(key)
    if not (isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v) and v[0] <= v[1]):
        raise ImubenchError(f"{where}.{key}: expected [low, high] with low <= high, got {v!r}")
    if positive and v[0] <= 0:
        raise ImubenchError(f"{where}.{key}: expected positive values, got {v!r}")
    return float(v[0]), float(v[1])


def _profile(spec: Any, where: str, *, translation: bool = False) -> Profile:
    if not isinstance(spec, dict):
        raise ImubenchError(f"{where}: expected a section with kind = \"swings\" or \"sines\"")
    kind = spec.get("kind")
    if translation:  # metres, free motion only
        if kind != "sines" or set(spec) - {"kind", "components", "amplitude_m", "frequency_hz", "ramp_s"}:
            raise ImubenchError(f"{where}: a translation is kind = \"sines\" with components, amplitude_m, frequency_hz (and ramp_s)")
        count, amp, ramp = spec.get("components"), spec.get("amplitude_m"), spec.get("ramp_s", 2.0)
        if not (isinstance(count, int) and not isinstance(count, bool) and count >= 1 and _is_number(amp) and amp > 0 and _is_number(ramp) and ramp > 0):
            raise ImubenchError(f"{where}: expected a positive integer components and positive amplitude_m and ramp_s")
        return Sines(count, float(amp), _range(spec, "frequency_hz", where), float(ramp))
    keys = {"swings": {"kind", "count", "amplitude_deg", "peak_rate_deg_s"}, "sines": {"kind", "components", "amplitude_deg", "frequency_hz", "ramp_s"}}
    if kind not in keys:
        raise ImubenchError(f"{where}.kind: expected \"swings\" or \"sines\", got {kind!r}")
    unknown = set(spec) - keys[kind]
    if unknown:
        raise ImubenchError(f"{where}: unknown keys {sorted(unknown)} for kind {kind!r} (known: {sorted(keys[kind])})")
    count_key = "count" if kind == "swings" else "components"
    count = spec.get(count_key)
    if not (isinstance(count, int) and not isinstance(count, bool) and count >= 1):
        raise ImubenchError(f"{where}.{count_key}: expected a positive integer, got {count!r}")
    if kind == "swings":
        lo, hi = _range(spec, "amplitude_deg", where)
        rlo, rhi = _range(spec, "peak_rate_deg_s", where)
        return Swings(count, (math.radians(lo), math.radians(hi)), (math.radians(rlo), math.radians(rhi)))
    amp = spec.get("amplitude_deg")
    ramp = spec.get("ramp_s", 2.0)
    if not (_is_number(amp) and amp > 0 and _is_number(ramp) and ramp > 0):
        raise ImubenchError(f"{where}: expected positive amplitude_deg and ramp_s, got {amp!r} and {ramp!r}")
    return Sines(count, math.radians(amp), _range(spec, "frequency_hz", where), float(ramp))


@dataclass(frozen=True)
class Trial:
    """A trial, ready to simulate.

    Attributes:
        name: the trial's name (its file name without ``.toml``).
        source: where it was read from.
        description: one line for reports.
        duration_s: length of the recording, seconds.
        initial_rad: yaw, pitch, roll at rest, rad.
        active_s: (start, end) of the motion, seconds.
        profiles: joint name -> profile.
        config: every device and environment setting after the overrides (``defaults.toml``'s shape).
        translation: axis (``x``, ``y``, ``z`` of the Vicon world) -> the profile of the whole L-frame carried along it,
            metres (a hand-held frame, as BROAD's translation trials are); empty: the tripod stands.
    """

    name: str
    source: str
    description: str
    duration_s: float
    initial_rad: tuple[float, float, float]
    active_s: tuple[float, float]
    profiles: Mapping[str, Profile]
    config: Mapping[str, Any]
    translation: Mapping[str, Profile] = field(default_factory=dict)


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``["wb3.gyro_noise_lsb=2", ...]`` -> nested dict; values are TOML (bare words are strings)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key or any(not part for part in key.split(".")):
            raise ImubenchError(f"the override {item!r}: expected section.key=value", option="overrides")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        node = out
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ImubenchError(f"the override {item!r}: {part} is set both as a value and as a section", option="overrides")
        node[leaf] = value
    return out


def load_trial(name_or_path: str | os.PathLike[str], overrides: Mapping[str, Any] | None = None) -> Trial:
    """The built-in trial ``name`` (``A``..``D``, ...) or a trial file (``*.toml``), with ``overrides``
    (:func:`parse_overrides` makes them from ``section.key=value`` texts)."""
    path = Path(name_or_path)
    if path.suffix == ".toml":
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise ImubenchError(f"{path}: cannot read the trial file: {err}") from None
        name, source = path.stem, str(path)
    else:
        resource = _resource("trials") / f"{name_or_path}.toml"
        if not resource.is_file():
            raise ImubenchError(f"no trial {str(name_or_path)!r}: the built-in trials are {builtin_trials()}, or give a .toml file")
        text, name, source = resource.read_text(encoding="utf-8"), str(name_or_path), f"sim_models/trials/{name_or_path}.toml"
    raw = _load_toml(text, source)
    config = _load_toml(_resource("defaults.toml").read_text(encoding="utf-8"), "sim_models/defaults.toml")
    config.update({"description": "", "duration_s": 0.0})
    overrides = copy.deepcopy(dict(overrides or {}))
    motion_raw = copy.deepcopy(raw.pop("motion", {}))
    for key, value in overrides.pop("motion", {}).items():  # motion.roll.count=10
        if isinstance(value, dict) and isinstance(motion_raw.get(key), dict):
            motion_raw[key] = {**motion_raw[key], **value}
        else:
            motion_raw[key] = value
    _merge(config, raw, source)
    try:
        _merge(config, overrides, "the overrides")
    except ImubenchError as err:
        raise ImubenchError(err.message, option="overrides") from None
    duration = config["duration_s"]
    if not duration > 0:
        raise ImubenchError(f"{source}: duration_s must be positive, got {duration!r}")
    if not isinstance(motion_raw, dict):
        raise ImubenchError(f"{source}: motion must be a section")
    unknown = set(motion_raw) - _MOTION_KEYS - set(_JOINTS) - set(TRANSLATION_AXES)
    if unknown:
        raise ImubenchError(f"{source}: unknown keys {sorted(unknown)} in [motion] (known: initial_deg, rest_s, {', '.join(_JOINTS + TRANSLATION_AXES)})")
    initial = motion_raw.get("initial_deg", [0.0, 0.0, 0.0])
    rest = motion_raw.get("rest_s", [2.0, 2.0])
    if not (isinstance(initial, list) and len(initial) == 3 and all(_is_number(v) for v in initial)):
        raise ImubenchError(f"{source}: motion.initial_deg: expected [yaw, pitch, roll] in degrees, got {initial!r}")
    if not (isinstance(rest, list) and len(rest) == 2 and all(_is_number(v) and v >= 0 for v in rest) and sum(rest) < duration):
        raise ImubenchError(f"{source}: motion.rest_s: expected [start, end] >= 0 seconds shorter than the trial, got {rest!r}")
    profiles = {j: _profile(motion_raw[j], f"{source}: motion.{j}") for j in _JOINTS if j in motion_raw}
    translation = {a: _profile(motion_raw[a], f"{source}: motion.{a}", translation=True) for a in TRANSLATION_AXES if a in motion_raw}
    return Trial(
        name=name,
        source=source,
        description=config.pop("description"),
        duration_s=float(config.pop("duration_s")),
        initial_rad=tuple(math.radians(v) for v in initial),
        active_s=(float(rest[0]), float(duration - rest[1])),
        profiles=profiles,
        config=config,
        translation=translation,
    )
