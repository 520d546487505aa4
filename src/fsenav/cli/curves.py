"""``fsenav curves``: plot training runs' learning curves."""

from __future__ import annotations

import argparse
from pathlib import Path

from fsenav.cli.commands import command_help
from fsenav.cli.common import SubParsers
from fsenav.core.errors import FsenavError


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "curves",
        help=command_help("curves"),
        description="One run: RUN/curves.png; several: shared axes, written to --out.",
    )
    parser.add_argument("runs", type=Path, nargs="+", metavar="RUN", help="training folders")
    parser.add_argument(
        "--out",
        type=Path,
        metavar="PNG",
        help="where the plot goes (default: the first RUN's curves.png)",
    )
    parser.set_defaults(func=_curves)


def _curves(args: argparse.Namespace) -> int:
    from fsenav.rl.curves import plot_learning_curves

    for run_dir in args.runs:
        if not (run_dir / "monitor").is_dir():
            raise FsenavError(f"{run_dir}: not a training folder (no monitor/ inside)")
    print(plot_learning_curves(args.runs, args.out))
    return 0
