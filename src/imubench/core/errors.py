"""The one exception type imubench raises for bad input."""

from __future__ import annotations

import os


class ImubenchError(ValueError):
    """Bad input: a file, a stream or an argument that is not what imubench expects.

    ``str(error)`` is a single line ``"<source>: line <n>: <what was expected>"`` (or
    ``sample <n>`` for in-memory data), so the command line can print it as is.

    Attributes:
        message: what was wrong and what was expected, without the location.
        source: the file path or stream name, or ``None``.
        line: 1-based line number in a text file, or ``None``.
        sample: 0-based sample index in a series, or ``None``.
        option: the argument (by its Python name: ``estimator``, ``fit_on``, ``rig``) that the caller should give or change,
            or ``None``: the library speaks of its own arguments, and the command line names the flag that sets it.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | os.PathLike[str] | None = None,
        line: int | None = None,
        sample: int | None = None,
        option: str | None = None,
    ) -> None:
        self.message = message
        self.option = option
        self.source = None if source is None else os.fspath(source)
        self.line = line
        self.sample = sample
        parts = []
        if self.source:
            parts.append(self.source)
        if line is not None:
            parts.append(f"line {line}")
        if sample is not None:
            parts.append(f"sample {sample}")
        super().__init__(": ".join([*parts, message]))

    def located(
        self,
        *,
        source: str | os.PathLike[str] | None = None,
        line: int | None = None,
    ) -> ImubenchError:
        """Return a copy that names ``source`` and ``line``; a sample index is replaced by the line."""
        return ImubenchError(
            self.message,
            source=source if source is not None else self.source,
            line=line if line is not None else self.line,
            sample=None if line is not None else self.sample,
            option=self.option,
        )
