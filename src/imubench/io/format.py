"""What a file format is to imubench: how to recognise it, read it and (where it makes sense) write it.

Every format module ends with its :class:`Format` (``FORMAT``); :data:`imubench.io.FORMATS` is their
registry, and another package adds a reader with an entry point of group ``imubench.formats`` that
names its :class:`Format`::

    [project.entry-points."imubench.formats"]
    myformat = "mypackage.formats:FORMAT"

Detection asks every format of the registry whether a path is its own (:attr:`Format.detect`, given a
:class:`Probe`); a path two formats claim is an error, so no order decides it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from imubench.core.series import Recording


@dataclass(frozen=True)
class Probe:
    """What detection knows of a path: the path, whether it is a folder, a file's first 8192 bytes and its first
    content line (text, or None where there is none: a folder, a binary file)."""

    path: Path
    is_dir: bool
    head: bytes = b""
    first_line: str | None = None


@dataclass(frozen=True, kw_only=True)
class Format:
    """A file format.

    Attributes:
        name: the format's name (``manifest.json``'s ``format``, and what the command line's format option takes).
        read: path -> :class:`~imubench.core.series.Recording`.
        text: a text format (its reader's errors name lines; a binary one's library errors are turned into
            ``ImubenchError`` by :func:`imubench.io.read`).
        detect: whether a :class:`Probe` is this format's (every format is asked; two that claim one path are an error).
        write: ``(series, path, *, overwrite, **options)``, or None for a read-only format.
        series_type: the series type :func:`imubench.io.write` writes in it.
        suffixes: file-name endings it is written with (the longest match picks the format).
        describes: how a file of the format looks, for the error that names what was expected ("" for a
            format of folders only).
        folder_describes: how a folder of the format looks ("" for a format of files only).
        pairs: a dataset file's reference stream and its raw IMU stream (BROAD's ``optical`` and ``imu``), by which a
            batch or a dataset scores the file as one recording; None for a format of one kind of stream.
    """

    name: str
    read: Callable[[str | os.PathLike[str]], Recording]
    text: bool
    detect: Callable[[Probe], bool]
    write: Callable[..., None] | None = None
    series_type: type | None = None
    suffixes: tuple[str, ...] = ()
    describes: str = ""
    folder_describes: str = ""
    pairs: tuple[str, str] | None = None


def by_first_line(sniff: Callable[[str], bool]) -> Callable[[Probe], bool]:
    """A text format's :attr:`Format.detect` from its sniff of the first content line."""
    return lambda probe: probe.first_line is not None and not probe.is_dir and sniff(probe.first_line)


def by_head(sniff: Callable[[bytes], bool]) -> Callable[[Probe], bool]:
    """A binary format's :attr:`Format.detect` from its sniff of the first bytes."""
    return lambda probe: not probe.is_dir and sniff(probe.head)
