"""The ``fsenav`` command: a thin layer that parses arguments and calls library functions.

Each subcommand lives in its own module with a ``register(subparsers)`` function that adds
its parser and sets ``func`` (taking the parsed namespace, returning an exit code). The
list in :func:`_subcommands` is the only registry. Every parser is a
:class:`fsenav.cli.common.Parser`: ``--help`` shows each default (taken from the library's
configs) and a usage error is one line with exit code 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any

from fsenav.cli.common import Parser, SubParsers
from fsenav.core.errors import FsenavError

Register = Callable[[SubParsers], None]


def _subcommands() -> list[Register]:
    # Imported here so that one broken module names itself.
    from fsenav.cli import (
        bench,
        curves,
        dataset,
        decisions,
        demo,
        evaluate,
        headroom,
        report,
        ros,
        seg,
        train,
        view,
    )

    return [
        demo.register,
        dataset.register,
        view.register,
        evaluate.register,
        train.register,
        curves.register,
        headroom.register,
        decisions.register,
        report.register,
        bench.register,
        seg.register,
        ros.register,
    ]


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="fsenav",
        description="Frontier Semantic Exploration for visual target navigation.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for register in _subcommands():
        register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fsenav`` console script."""
    parser = build_parser()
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
