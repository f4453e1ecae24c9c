"""The one shape of imubench's extension points: a registry of named entries, the built-in ones named by
``"module:attribute"`` and imported only when used, and other packages' through an entry-point group.

Each extension point (estimators, alignment methods, file formats, data-health checks) is one
:class:`Registry`; a package adds an entry with one line in its ``pyproject.toml`` and no edit to
imubench::

    [project.entry-points."imubench.methods"]
    mymethod = "mypackage.sync:METHOD"

A name is registered once: an entry point that repeats a built-in name is an error naming both,
never a silent replacement.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from importlib import import_module
from importlib.metadata import entry_points
from typing import Any, Generic, TypeVar

from imubench.core.errors import ImubenchError

T = TypeVar("T")


def load_target(target: str) -> Any:
    """The object a ``"module:attribute"`` string names."""
    module, _, attr = target.partition(":")
    return getattr(import_module(module), attr) if attr else import_module(module)


class Registry(Mapping[str, T], Generic[T]):
    """Name -> entry of one extension point: ``builtin`` (name -> ``"module:attribute"``, in the order entries
    are tried where order matters), then the entry points of ``group`` in the order they are found.

    A mapping: ``registry[name]`` loads the entry; iteration gives the names without importing anything but
    the entry points' own metadata. ``what`` names the kind of entry in errors (``"alignment method"``). With
    ``kind``, an entry must be an instance of it whose attribute ``key`` is its name (an ImubenchError otherwise).
    """

    def __init__(self, group: str, builtin: Mapping[str, str], what: str, kind: type | None = None, key: str = "name") -> None:
        self.group, self.builtin, self.what, self.kind, self.key = group, builtin, what, kind, key  # builtin held, not copied
        self._loaded: dict[str, T] = {}
        self._added: dict[str, T] = {}
        self._found: list[Any] | None = None  # the group's entry points, read once per process (a scan costs milliseconds)

    def _entry_points(self) -> list[Any]:
        if self._found is None:
            self._found = list(entry_points(group=self.group))
        return self._found

    def refresh(self) -> None:
        """Read the entry points again (after installing a package into the running process) and forget what was loaded."""
        self._found = None
        self._loaded.clear()

    def targets(self) -> dict[str, str]:
        """Every name -> where it comes from (the built-in target, or the entry point's value)."""
        names = dict(self.builtin)
        names.update({name: "(registered in this process)" for name in self._added})
        for ep in self._entry_points():
            if ep.name in names:
                raise ImubenchError(f"the entry point {ep.value!r} of group {self.group} registers the {self.what} {ep.name!r}, "
                                    f"which {names[ep.name]} registers already: rename one")
            names[ep.name] = ep.value
        return names

    def add(self, name: str, entry: T) -> T:
        """Register ``entry`` under ``name`` in this process (a test, a notebook); a name is registered once."""
        if name in self.builtin or name in self._added:
            raise ImubenchError(f"an {self.what} {name!r} is registered already")
        self._added[name] = self._checked(name, entry)
        return entry

    def remove(self, name: str) -> None:
        """Take back an entry :meth:`add` registered in this process (built-in and entry-point entries stay)."""
        if name not in self._added:
            raise ImubenchError(f"the {self.what} {name!r} was not registered in this process")
        del self._added[name]

    def _checked(self, name: str, entry: Any) -> T:
        if self.kind is not None and not (isinstance(entry, self.kind) and getattr(entry, self.key) == name):
            raise ImubenchError(f"the {self.what} {name!r} must be a {self.kind.__name__} whose {self.key} is {name!r}, got {entry!r}")
        return entry

    def __getitem__(self, name: str) -> T:
        if name in self._loaded:
            return self._loaded[name]
        if name in self._added:
            return self._added[name]
        if name in self.builtin:
            entry = load_target(self.builtin[name])
        else:
            found = [ep for ep in self._entry_points() if ep.name == name]
            if not found:
                raise KeyError(name)
            entry = found[0].load()
        self._loaded[name] = self._checked(name, entry)
        return self._loaded[name]

    def get_or_raise(self, name: str, *, sort: bool = False) -> T:
        """``self[name]``, or an error that lists the names there are (``sort``: alphabetically, else in order)."""
        try:
            return self[name]
        except KeyError:
            names = sorted(self) if sort else list(self)
            raise ImubenchError(f"unknown {self.what} {name!r}: expected one of {names}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.targets())

    def __len__(self) -> int:
        return len(self.targets())

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.targets()
