"""``fsenav curves``: plot training runs' learning curves."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from fsenav.cli.commands import command_help
from fsenav.cli.common import SubParsers, positive_int
from fsenav.core.errors import FsenavError


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "curves",
        help=command_help("curves"),
        description="One run: RUN/curves.png; several: shared axes, written to --out. "
        "--table prints what the logs say instead (is PPO learning?).",
    )
    parser.add_argument("runs", type=Path, nargs="+", metavar="RUN", help="training folders")
    parser.add_argument(
        "--out",
        type=Path,
        metavar="PNG",
        help="where the plot goes (default: the first RUN's curves.png)",
    )
    parser.add_argument(
        "--table",
        action="store_true",
        help="print a markdown table per run (success and SPL of the first and last --window "
        "episodes; medians of approx KL, clip fraction, explained variance, value and entropy "
        "loss over the last --window updates) instead of plotting",
    )
    parser.add_argument("--json", action="store_true", help="with --table: one JSON line a run")
    parser.add_argument(
        "--window", type=positive_int, default=100, help="episodes / updates summarised"
    )
    parser.set_defaults(func=_curves)


def _curves(args: argparse.Namespace) -> int:
    from fsenav.rl.curves import plot_learning_curves, summarize_run, summary_table

    for run_dir in args.runs:
        if not (run_dir / "monitor").is_dir():
            raise FsenavError(f"{run_dir}: not a training folder (no monitor/ inside)")
    if args.json and not args.table:
        raise FsenavError("--json goes with --table")
    if args.table:
        summaries = [summarize_run(run_dir, args.window) for run_dir in args.runs]
        if args.json:
            for summary in summaries:
                print(json.dumps(asdict(summary)))
        else:
            print(summary_table(summaries))
        return 0
    print(plot_learning_curves(args.runs, args.out))
    return 0
