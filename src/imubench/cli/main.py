"""``imubench``: score attitude estimates against motion capture.

One module per subcommand (``score``, ``calibrate``, ``estimate``, ``simulate``, ``paper``, ``batch``,
``tune``, ``audit``, ``compare``), each with its :class:`~imubench.cli.common.Command` (its options and what it
runs); they are the registry :data:`COMMANDS`, which another package adds to through the entry-point group
``imubench.commands``. The device drivers' ``record`` and ``emulate`` come that way too, declared in
pyproject.toml as an outside plugin's would be: the command line does not know them. What they share is in
:mod:`imubench.cli.common`, what ``score`` prints in :mod:`imubench.cli.tables`. Each calls the library;
none computes.

Exit status: 0 success; 2 bad input or arguments (one line on stderr naming the file,
the line or sample, and what was expected); 3 a result was written but is not a score: an
alignment failed its acceptance test (``score``) or a job failed (``batch``); 1 an unexpected
internal error.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from imubench import __version__
from imubench.cli.common import EXIT_FAILED, Command, error_line
from imubench.core.errors import ImubenchError
from imubench.core.registry import Registry

#: The built-in subcommands, in the order ``--help`` lists them: name -> the attribute that holds its Command.
BUILTIN: dict[str, str] = {
    "score": "imubench.cli.score:COMMAND",
    "calibrate": "imubench.cli.calibrate:COMMAND",
    "estimate": "imubench.cli.estimate:COMMAND",
    "simulate": "imubench.cli.simulate:COMMAND",
    "paper": "imubench.cli.paper:COMMAND",
    "batch": "imubench.cli.batch:COMMAND",
    "tune": "imubench.cli.tune:COMMAND",
    "audit": "imubench.cli.audit:COMMAND",
    "compare": "imubench.cli.compare:COMMAND",
}
#: The subcommands by name (built-in, then entry points of group ``imubench.commands``).
COMMANDS: Registry[Command] = Registry("imubench.commands", BUILTIN, "subcommand", Command)


#: The options ``imubench`` itself takes before a subcommand and that leave the subcommand to parse.
GLOBAL_FLAGS = ("-q", "--quiet")


def command_of(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names (its first word, past the global ``-q``), or None where it names none
    (``--help``, ``--version``, a word no subcommand has): then the parser of every subcommand is built."""
    for word in argv:
        if word in GLOBAL_FLAGS:
            continue
        return word if not word.startswith("-") and word in COMMANDS else None  # `in` reads the entry points: a clash is an error
    return None


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or with ``only`` of that one alone (what a run of one subcommand parses: the
    other subcommands' modules are not imported)."""
    parser = argparse.ArgumentParser(
        prog="imubench",
        description="Measure how well IMUs and attitude filters estimate orientation against optical motion capture.",
        epilog="Run `imubench COMMAND --help` for a command's options and examples.",
    )
    parser.add_argument("--version", action="version", version=f"imubench {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    # the global options are accepted after the subcommand too (imubench score DIR -q)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="print nothing but errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in [only] if only is not None else COMMANDS:
        try:
            command = COMMANDS[name]
        except ImportError as err:  # a plugin whose package is declared but cannot be imported here: the others still run
            if name in BUILTIN:
                raise
            print(f"imubench: warning: the subcommand {name!r} ({COMMANDS.targets()[name]}) cannot be loaded: {err}", file=sys.stderr)
            continue
        command.add_parser(sub, common)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(command_of(argv))
    args = parser.parse_args(argv)
    try:
        status = COMMANDS[args.command].run(args)
    except ImubenchError as err:
        print(error_line(err), file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of a pipe (| head) stopped reading: not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return status or 0


__all__ = ["BUILTIN", "COMMANDS", "EXIT_FAILED", "build_parser", "command_of", "main"]

if __name__ == "__main__":
    raise SystemExit(main())
