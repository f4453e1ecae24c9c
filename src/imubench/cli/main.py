"""``imubench``: score attitude estimates against motion capture.

One module per subcommand (``score``, ``calibrate``, ``estimate``, ``simulate``, ``paper``, ``batch``,
``audit``, and ``record``/``emulate`` in ``hardware``), each with its options (``add_parser``) and what it
runs (``run``); what they share is in :mod:`imubench.cli.common`, what ``score`` prints in
:mod:`imubench.cli.tables`. Each calls the library; none computes.

Exit status: 0 success; 2 bad input or arguments (one line on stderr naming the file,
the line or sample, and what was expected); 3 a result was written but is not a score: an
alignment failed its acceptance test (``score``) or a job failed (``batch``); 1 an unexpected
internal error.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from imubench import __version__
from imubench.cli import audit, batch, calibrate, estimate, hardware, paper, score, simulate
from imubench.cli.common import EXIT_FAILED
from imubench.core.errors import ImubenchError

#: Each subcommand: how its options are added to the parser, and what it runs (in the order ``--help`` lists them).
COMMANDS: dict[str, tuple[Callable[..., None], Callable[[argparse.Namespace], int | None]]] = {
    "score": (score.add_parser, score.run),
    "calibrate": (calibrate.add_parser, calibrate.run),
    "estimate": (estimate.add_parser, estimate.run),
    "simulate": (simulate.add_parser, simulate.run),
    "paper": (paper.add_parser, paper.run),
    "batch": (batch.add_parser, batch.run),
    "audit": (audit.add_parser, audit.run),
    "record": (hardware.add_record_parser, hardware.run_record),
    "emulate": (hardware.add_emulate_parser, hardware.run_emulate),
}


def build_parser() -> argparse.ArgumentParser:
    """The parser of every subcommand."""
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
    for add_parser, _ in COMMANDS.values():
        add_parser(sub, common)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = COMMANDS[args.command][1](args)
    except ImubenchError as err:
        print(f"imubench: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of a pipe (| head) stopped reading: not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return status or 0


__all__ = ["COMMANDS", "EXIT_FAILED", "build_parser", "main"]

if __name__ == "__main__":
    raise SystemExit(main())
