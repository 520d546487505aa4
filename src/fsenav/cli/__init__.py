"""The ``fsenav`` command: a thin layer that parses arguments and calls library functions.

Each subcommand lives in its own module with a ``register(subparsers)`` function that adds
its parser and sets ``func`` (taking the parsed namespace, returning an exit code). The
explicit table :data:`SUBCOMMANDS` is the only registry.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from fsenav.core.errors import FsenavError

Register = Callable[["argparse._SubParsersAction[argparse.ArgumentParser]"], None]


def _subcommands() -> list[Register]:
    # Imported here so `fsenav --help` stays fast and one broken module names itself.
    from fsenav.cli import bench, dataset, demo, evaluate, headroom, report, seg, train, view

    return [
        demo.register,
        dataset.register,
        view.register,
        evaluate.register,
        train.register,
        headroom.register,
        report.register,
        bench.register,
        seg.register,
    ]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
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
    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
    except FsenavError as err:
        print(f"fsenav: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("fsenav: interrupted", file=sys.stderr)
        return 130
    return code


def run() -> None:
    sys.exit(main())
