"""The files imubench reads and writes, as a public API: what kind of file a path is (and its SHA-256), its
bytes and JSON (duplicate keys refused, with their line), and new files and folders written whole or not at
all (a temporary beside the target, renamed into place; nothing a user recorded is overwritten without asking).

Every error names the file and, where there is one, the 1-based line, and says what was expected.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from imubench.core.errors import ImubenchError

_KINDS = {stat.S_ISDIR: "a folder", stat.S_ISFIFO: "a named pipe", stat.S_ISCHR: "a character device",
          stat.S_ISBLK: "a block device", stat.S_ISSOCK: "a socket"}


def regular_file(path: str | os.PathLike[str]) -> Path:
    """``path`` if it is a regular file (a symlink to one is fine); else the project error.

    Checked before anything opens the file, so a named pipe or a device never blocks a reader.
    """
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise ImubenchError("no such file", source=p) from None
    except (OSError, ValueError) as err:
        raise ImubenchError(f"cannot read the file: {getattr(err, 'strerror', None) or err}", source=p) from None
    if not stat.S_ISREG(mode):
        kind = next((name for test, name in _KINDS.items() if test(mode)), "not a regular file")
        raise ImubenchError(f"expected a regular file, found {kind}", source=p)
    return p


def resolved(path: str | os.PathLike[str]) -> Path:
    """``path`` made absolute with every symlink followed; a symlink loop (or a path that cannot be followed) is the
    project error naming it, not pathlib's ``RuntimeError``."""
    try:
        return Path(path).resolve()
    except (RuntimeError, OSError) as err:  # a symlink loop is RuntimeError before Python 3.13, OSError after
        raise ImubenchError(f"cannot follow the path: {err}", source=path) from None


def read_bytes(path: str | os.PathLike[str]) -> bytes:
    """The bytes of a regular file, or the project error naming it."""
    p = regular_file(path)
    try:
        return p.read_bytes()
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=p) from None


def _sha256(p: Path) -> str:
    import hashlib

    digest = hashlib.sha256()
    try:
        with open(p, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError as err:
        raise ImubenchError(f"cannot read the file: {err.strerror or err}", source=p) from None
    return digest.hexdigest()


def describe_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """``path``, its size in bytes and its SHA-256 digest (hex), for a result's provenance. A folder (a ROS 2
    bag, a EuRoC dataset) is described by the total size of its files and the SHA-256 of the lines
    ``<digest>  <relative path>`` of every file in it, in path order (``sha256sum``'s layout)."""
    import hashlib

    p = Path(path)
    if p.is_dir():
        files = sorted(f for f in p.rglob("*") if f.is_file())
        listing = "".join(f"{_sha256(f)}  {f.relative_to(p).as_posix()}\n" for f in files)
        return {"path": str(p), "bytes": sum(f.stat().st_size for f in files), "files": len(files),
                "sha256": hashlib.sha256(listing.encode()).hexdigest()}
    p = regular_file(path)
    return {"path": str(p), "bytes": p.stat().st_size, "sha256": _sha256(p)}


class _DuplicateKey(ValueError):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's pairs as a dict, refusing a key given twice (json keeps the last one silently)."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def read_json(path: str | os.PathLike[str], what: str = "JSON file") -> object:
    """A parsed JSON document; every way a file can fail to be JSON is the project error."""
    p = Path(path)
    raw = read_bytes(p)
    try:
        return json.loads(raw.decode("utf-8-sig"), object_pairs_hook=_unique_keys)
    except _DuplicateKey as err:
        text, quoted = raw.decode("utf-8-sig"), json.dumps(err.key)
        second = text.find(quoted, text.find(quoted) + 1)  # the line of the second one, where the text has it verbatim
        raise ImubenchError(f"not a readable {what}: the key {err.key!r} is given twice in one object (which one is meant?)",
                            source=p, line=text.count("\n", 0, second) + 1 if second >= 0 else None) from None
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ImubenchError(f"not a readable {what}: expected UTF-8 text, found an undecodable byte", source=p, line=line) from None
    except json.JSONDecodeError as err:
        raise ImubenchError(f"not a readable {what}: {err.msg} (column {err.colno})", source=p, line=err.lineno) from None
    except RecursionError:
        raise ImubenchError(f"not a readable {what}: nested too deeply", source=p) from None
    except ValueError as err:  # e.g. an integer with more digits than Python converts
        raise ImubenchError(f"not a readable {what}: {err}", source=p) from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def _writable_folder(p: Path) -> None:
    """The folder of ``p`` exists and is writable, or it can be made (its nearest existing ancestor is a writable
    folder: :func:`new_path` makes the missing ones, as a plot folder's are)."""
    existing = p.absolute().parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ImubenchError(f"cannot make the folder {p.parent}: {existing} is a file", source=p)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ImubenchError(f"cannot write into the folder {existing}", source=p)


def check_new_file(path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Check, before any work, that :func:`new_path` will be able to write ``path``."""
    p = Path(path)
    if p.is_dir():
        raise ImubenchError("expected a file name, found a folder", source=p)
    if (p.exists() or p.is_symlink()) and not overwrite:
        raise ImubenchError("the file exists; refusing to overwrite it", option="overwrite", source=p)
    _writable_folder(p)
    return p


@contextmanager
def new_path(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[Path]:
    """A temporary path to write a file that must not exist yet (unless ``overwrite``).

    Nothing a user recorded is replaced without asking: an existing file raises
    :class:`ImubenchError`. The caller writes to the yielded temporary path, a new file with a
    unique name in the target's folder (``tempfile.mkstemp``: created exclusively, so a planted
    symlink is never followed), which is renamed into place when the block completes; a
    failed or killed write leaves no partial file under the target's name.
    """
    p = check_new_file(path, overwrite=overwrite)
    p.parent.mkdir(parents=True, exist_ok=True)
    # the suffix is kept: some writers (ezc3d) insist on it
    fd, name = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".part{p.suffix}", dir=p.parent)
    os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes it 0600; the result gets the usual permissions
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        if not overwrite and (p.exists() or p.is_symlink()):
            raise ImubenchError("the file appeared while it was being written; refusing to overwrite it", source=p)
        os.replace(tmp, p)
    finally:
        if tmp.exists() or tmp.is_symlink():
            tmp.unlink()


def check_new_folder(path: str | os.PathLike[str], *, overwrite: bool = False, marker: str | None = None) -> Path:
    """Check, before any work, that :func:`new_folder` may write the folder ``path``.

    An existing non-empty folder needs ``overwrite``, and is replaced only if it holds
    ``marker`` (the file that says it is this kind of imubench output): ``overwrite`` never
    deletes a folder of someone else's files.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ImubenchError("expected a folder, found a file", source=p)
    if p.is_dir() and any(p.iterdir()):
        if not overwrite:
            raise ImubenchError("the folder exists and is not empty; refusing to overwrite it", option="overwrite", source=p)
        if marker is not None and not (p / marker).is_file():
            raise ImubenchError(
                f"the folder is not empty and holds no {marker}: it is not an imubench output of this kind, so it is not"
                " replaced even when overwriting; choose another folder",
                source=p,
            )
    parent = p.absolute().parent
    existing = next(a for a in (parent, *parent.parents) if a.exists())  # missing parents are created
    if not existing.is_dir():
        raise ImubenchError(f"{existing} is a file, not a folder", source=p)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ImubenchError(f"cannot write into the folder {existing}", source=p)
    return p


@contextmanager
def new_folder(path: str | os.PathLike[str], *, overwrite: bool = False, marker: str | None = None) -> Iterator[Path]:
    """A fresh temporary folder for a multi-file output, swapped in for ``path`` when complete.

    The files are written into a unique hidden folder beside ``path``; when the block
    completes, the old folder (if ``overwrite`` allowed one, see :func:`check_new_folder`)
    is renamed aside, the new one renamed into place, and the old one deleted. A failed or
    killed run leaves the old complete folder (or nothing), never a mix of old and new files.
    """
    p = check_new_folder(path, overwrite=overwrite, marker=marker)
    parent = p.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".part", dir=parent))
    os.chmod(tmp, 0o777 & ~_UMASK)
    try:
        yield tmp
        old = None
        if p.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".old", dir=parent))
            os.replace(p, old / p.name)
        os.replace(tmp, p)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


@contextmanager
def new_text_file(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[IO[str]]:
    """:func:`new_path`, opened as UTF-8 text with ``\\n`` line endings."""
    with new_path(path, overwrite=overwrite) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        yield fh
