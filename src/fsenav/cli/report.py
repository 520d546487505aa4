"""``fsenav report``: one Markdown table from several ``fsenav eval`` runs, beside the paper,
and their episodes' outcome classes (:mod:`fsenav.eval.outcomes`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fsenav.cli.commands import command_help
from fsenav.cli.common import SubParsers
from fsenav.core.errors import FsenavError


def register(sub: SubParsers) -> None:
    parser = sub.add_parser("report", help=command_help("report"))
    parser.add_argument("runs", type=Path, nargs="+", help="output folders of `fsenav eval`")
    parser.add_argument("--out", type=Path, help="also write the table to this Markdown file")
    parser.add_argument(
        "--paired",
        action="store_true",
        help="with exactly two runs: what each episode's outcome became, and steps where both "
        "succeed",
    )
    parser.set_defaults(func=_report)


def _report(args: argparse.Namespace) -> int:
    from fsenav.eval.pairing import pair_runs, paired_table
    from fsenav.eval.report import (
        comparison_table,
        floor_table,
        outcome_table,
        verification_table,
    )
    from fsenav.eval.runner import EPISODES_FILE, read_done, read_run_outcomes
    from fsenav.io.atomic import write_text_atomic

    if args.paired and len(args.runs) != 2:
        raise FsenavError(f"--paired compares exactly two runs, got {len(args.runs)}")
    summaries = []
    for run in args.runs:
        path = run / "summary.json"
        try:
            summaries.append(json.loads(path.read_text(encoding="utf-8")))
        except FileNotFoundError:
            raise FsenavError(
                f"{path}: no summary; run `fsenav eval ... --out {run}` first"
            ) from None
        except json.JSONDecodeError as exc:
            raise FsenavError(f"{path}: malformed summary ({exc.msg})") from None
    table = comparison_table(summaries)
    named = {str(r): s for r, s in zip(args.runs, summaries, strict=True)}
    floors = floor_table(named)
    if floors:  # multi-floor runs: same- and cross-floor episodes apart
        table += "\n" + floors
    table += "\n" + outcome_table({str(r): read_run_outcomes(r) for r in args.runs}, "run")
    if any("verification" in s for s in summaries):
        table += "\n" + verification_table(named, "run")
    if args.paired:
        first, second = args.runs
        paired = pair_runs(read_done(first / EPISODES_FILE), read_done(second / EPISODES_FILE))
        table += "\n" + paired_table(str(first), str(second), paired)
    if args.out is not None:
        write_text_atomic(args.out, table)
    print(table, end="")
    return 0
