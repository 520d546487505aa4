"""The ``fsenav`` command: a thin layer that parses arguments and calls library functions.

Each subcommand lives in its own module with a ``register(subparsers)`` function that adds
its parser and sets ``func`` (taking the parsed namespace, returning an exit code). The
table :data:`fsenav.cli.commands.COMMANDS` is the only registry; only the module of the
subcommand being run is imported. Every parser is a
:class:`fsenav.cli.common.Parser`: ``--help`` shows each default (taken from the library's
configs) and a usage error is one line with exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from fsenav.cli.commands import COMMANDS
from fsenav.cli.common import Parser
from fsenav.core.errors import FsenavError

ALL = None
"""``build_parser(only=ALL)``: every subcommand's full parser."""


def build_parser(only: str | None = ALL) -> argparse.ArgumentParser:
    """The ``fsenav`` parser: every subcommand's full parser, or only that of ``only``.

    The others are then listed by their one-line help alone, so ``fsenav --help`` and
    ``fsenav eval ...`` import nothing of the other subcommands (their modules import torch,
    sb3 and the simulator); ``only=""`` lists them all that way.
    """
    parser = Parser(
        prog="fsenav",
        description="Frontier Semantic Exploration for visual target navigation.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, command in COMMANDS.items():
        if only is ALL or name == only:
            # Imported here so that one broken module names itself.
            module = importlib.import_module(f"fsenav.cli.{command.module}")
            module.register(sub)
        else:
            sub.add_parser(name, help=command.help, add_help=False)
    return parser


def _command_of(argv: Sequence[str]) -> str:
    """The subcommand ``argv`` names ("" if none: the top-level options alone)."""
    first = next((a for a in argv if not a.startswith("-")), "")
    return first if first in COMMANDS else ""


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fsenav`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(only=_command_of(argv))
    try:
        args = parser.parse_args(argv)
    except SystemExit as done:  # --help (0) or a usage error (2), already printed
        return done.code if isinstance(done.code, int) else 2
    previous = _interrupt_on_sigterm()
    try:
        code: int = args.func(args)
    except FsenavError as err:
        print(f"fsenav: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("fsenav: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return code


def _interrupt_on_sigterm() -> Any:
    """Treat SIGTERM (``kill``, ``pkill``, a job scheduler) like Ctrl-C, so that ``finally``
    blocks and ``with`` pools run: worker processes are stopped with the command instead of
    living on. Returns the previous handler (None off the main thread, where nothing is set)."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, interrupt)


def run() -> None:
    sys.exit(main())
