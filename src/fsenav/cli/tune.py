"""``fsenav tune``: choose the agent's evidence and verification settings on a tune split.

``tune verify`` picks the verification thresholds from recorded evidence (no new episodes);
``tune grid`` evaluates a grid of settings, one resumable ``fsenav eval`` run per point, and
picks the best. Both print a Markdown table (and ``--json`` the figures) for RESULTS.md to quote.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import itertools
import json
from pathlib import Path
from typing import Any

from fsenav.cli.commands import command_help
from fsenav.cli.common import RawDescriptionHelpFormatter, SubParsers, add_field, positive_int
from fsenav.cli.evaluate import add_agent_arguments, add_seg_argument, agent_config
from fsenav.core.errors import FsenavError
from fsenav.eval.runner import EvalConfig

VERIFY_EXAMPLE = """\
example (record, then choose):
  fsenav dataset generate --split tune --houses 15 --episodes-per-house 4 --seed 2 \\
      --world zoned --out runs/data/zoned-tune-b2
  fsenav eval --method frontier --split tune --dataset-dir runs/data/zoned-tune-b2 --verify \\
      --verify-min-goal-pixels 0 --verify-min-goal-share 0 --out runs/tune/frontier-record
  fsenav tune verify runs/tune/frontier-record
"""

GRID_EXAMPLE = """\
example:
  fsenav tune grid --method frontier --split tune --dataset-dir runs/data/zoned-tune-b2 \\
      --verify --set category-min-frames=1,2,3 --set target-min-cells=2,4 --out runs/tune/grid
"""


def register(sub: SubParsers) -> None:
    parser = sub.add_parser("tune", help=command_help("tune"))
    verbs = parser.add_subparsers(dest="tune_command", required=True, metavar="VERB")

    verify = verbs.add_parser(
        "verify",
        help="choose the verification thresholds from recording runs' evidence",
        description="Reads OUT/summary.json and OUT/episodes.jsonl of `fsenav eval` runs made "
        "with verification on and both thresholds 0; each STOP's verdict, labelled by the "
        "episode's outcome, is a sample.",
        epilog=VERIFY_EXAMPLE,
        formatter_class=RawDescriptionHelpFormatter,
    )
    verify.add_argument(
        "runs", type=Path, nargs="+", help="folders of recording `fsenav eval` runs"
    )
    verify.add_argument(
        "--min-true-kept",
        type=float,
        default=0.95,
        help="share of the true goals the chosen pair must still confirm",
    )
    verify.add_argument(
        "--pixels", type=_int_list, help="candidate min goal pixels, comma-separated"
    )
    verify.add_argument(
        "--shares", type=_float_list, help="candidate min goal shares, comma-separated"
    )
    verify.add_argument(
        "--scores",
        type=_float_list,
        help="candidate score thresholds, comma-separated (default: every score the runs "
        "recorded goal pixels at)",
    )
    verify.add_argument("--json", action="store_true", help="print the figures as JSON")
    verify.set_defaults(func=_verify)

    grid = verbs.add_parser(
        "grid",
        help="evaluate a grid of agent settings on a split and pick the best",
        description="One `fsenav eval` run per grid point in OUT/<flag=value,...>/ (each "
        "resumable); the best point has the highest SR, then the fewest false-positive STOPs, "
        "then the shortest episodes. Flags not in the grid keep their values below.",
        epilog=GRID_EXAMPLE,
        formatter_class=RawDescriptionHelpFormatter,
    )
    grid.add_argument("--method", required=True, help="method of every run")
    grid.add_argument("--split", default="tune", help="split name of --dataset-dir, or a folder")
    add_field(grid, "--dataset-dir", EvalConfig, "dataset_dir", type=Path)
    add_field(grid, "--episodes", EvalConfig, "episodes", type=positive_int)
    add_field(grid, "--workers", EvalConfig, "workers", type=positive_int)
    add_seg_argument(grid, EvalConfig)
    add_agent_arguments(grid)
    add_field(grid, "--checkpoint", EvalConfig, "checkpoint", type=Path)
    add_field(grid, "--elevation", EvalConfig, "elevation", action="store_true")
    grid.add_argument(
        "--set",
        action="append",
        required=True,
        metavar="FLAG=V1,V2",
        help="a grid axis: an agent flag of `fsenav eval` without its dashes and its values "
        "(repeat for more axes)",
    )
    grid.add_argument("--out", type=Path, required=True, help="folder of the grid's runs")
    grid.add_argument("--json", action="store_true", help="print the figures as JSON")
    grid.set_defaults(func=_grid, parser=grid)


def _int_list(text: str) -> list[int]:
    try:
        return [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected whole numbers such as 0,200,400, got {text!r}"
        ) from None


def _float_list(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected numbers such as 0,0.02,0.05, got {text!r}"
        ) from None


def _read_summary(run: Path) -> dict[str, Any]:
    path = run / "summary.json"
    try:
        return dict(json.loads(path.read_text(encoding="utf-8")))
    except FileNotFoundError:
        raise FsenavError(f"{path}: no summary; let `fsenav eval ... --out {run}` finish") from None
    except json.JSONDecodeError as exc:
        raise FsenavError(f"{path}: malformed summary ({exc.msg})") from None


def _verify(args: argparse.Namespace) -> int:
    from fsenav.eval.runner import EPISODES_FILE, read_done
    from fsenav.eval.tuning import (
        PIXEL_GRID,
        SHARE_GRID,
        best_per_score,
        check_recording_config,
        choose,
        common_scores,
        evidence_ranges,
        labelled_evidence,
        merge_evidence,
        recorded_score,
        score_table,
        sweep,
        sweep_table,
    )

    if not 0.0 <= args.min_true_kept <= 1.0:
        raise FsenavError(f"--min-true-kept must lie in [0, 1], got {args.min_true_kept}")
    parts = []
    for run in args.runs:
        agent = _read_summary(run)["config"]["agent"]
        check_recording_config(agent["verify"], str(run))
        parts.append(labelled_evidence(read_done(run / EPISODES_FILE), recorded_score(agent)))
    evidence = merge_evidence(parts)
    if not evidence.samples:
        raise FsenavError("no episode of these runs ended in a verified STOP: nothing to tune on")
    score_grid = args.scores or common_scores(evidence.samples)
    scores = sweep(
        evidence.samples, args.pixels or PIXEL_GRID, args.shares or SHARE_GRID, score_grid
    )
    chosen = choose(scores, args.min_true_kept)
    per_score = best_per_score(scores, args.min_true_kept)
    figures = {
        "episodes": evidence.episodes,
        "samples": len(evidence.samples),
        "unlabelled_rejections": evidence.unlabelled,
        "ranges": evidence_ranges(evidence.samples),
        "min_true_kept": args.min_true_kept,
        "chosen": dataclasses.asdict(chosen),
        "best_per_score": [
            {"score_threshold": v, "best": None if b is None else dataclasses.asdict(b)}
            for v, b in per_score
        ],
        "grid": [dataclasses.asdict(s) for s in scores],
    }
    if args.json:
        print(json.dumps(figures, indent=2))
        return 0
    ranges = figures["ranges"]
    true, false = ranges["true_goals"], ranges["false_detections"]
    print(
        f"{evidence.episodes} episodes, {len(evidence.samples)} verified STOPs: "
        f"{true['count']} at true goals (goal pixels {true['goal_pixels_min']:g}-"
        f"{true['goal_pixels_max']:g}, share {true['share_min']:.3f}-{true['share_max']:.3f}), "
        f"{false['count']} false detections (goal pixels {false['goal_pixels_min']:g}-"
        f"{false['goal_pixels_max']:g}, share {false['share_min']:.3f}-"
        f"{false['share_max']:.3f}); {evidence.unlabelled} rejected while recording\n"
    )
    print("The best pair at each score threshold (goal pixels counted at that score):\n")
    print(score_table(per_score, chosen))
    print(
        f"At score {chosen.score_threshold:g}, each cell: true goals confirmed / false "
        "detections confirmed.\n"
    )
    print(sweep_table(scores, chosen))
    print(
        f"chosen (keeps >= {args.min_true_kept:.0%} of true goals, fewest false): "
        f"--verify-score-threshold {chosen.score_threshold:g} "
        f"--verify-min-goal-pixels {chosen.min_goal_pixels} "
        f"--verify-min-goal-share {chosen.min_goal_share:g} "
        f"({chosen.true_kept}/{chosen.true_total} true kept, "
        f"{chosen.false_accepted}/{chosen.false_total} false accepted)"
    )
    return 0


def _grid_axes(parser: argparse.ArgumentParser, sets: list[str]) -> list[tuple[str, list[str]]]:
    """``[(flag, [values])]`` from ``--set FLAG=V1,V2``, each flag an agent option of ``parser``."""
    options = {a.option_strings[0][2:]: a for a in parser._actions if a.option_strings}
    tunable = {
        name
        for name in options
        if name.startswith(("verify-", "category-", "target-", "new-storey-")) and name != "verify"
    }
    axes: list[tuple[str, list[str]]] = []
    for text in sets:
        flag, sep, values = text.partition("=")
        if not sep or not values or flag not in tunable:
            raise FsenavError(
                f"--set {text!r}: expected FLAG=V1,V2 with FLAG one of {', '.join(sorted(tunable))}"
            )
        if flag in (name for name, _ in axes):
            raise FsenavError(f"--set {flag}: given twice")
        axes.append((flag, values.split(",")))
    return axes


def _check_same_settings(out: Path, config: EvalConfig) -> None:
    """Refuse to resume a grid point's folder that holds a run of other agent settings."""
    path = out / "summary.json"
    if not path.exists():
        return
    old = _read_summary(out)["config"].get("agent")
    new = dataclasses.asdict(dataclasses.replace(config.agent, camera=config.camera))
    if old != json.loads(json.dumps(new)):
        raise FsenavError(f"{out}: holds a run of other agent settings; use another --out")


def _grid(args: argparse.Namespace) -> int:
    from fsenav.eval.runner import run_evaluation
    from fsenav.eval.tuning import best_point, grid_point, grid_table, point_name

    parser: argparse.ArgumentParser = args.parser
    axes = _grid_axes(parser, args.set)
    actions = {a.option_strings[0][2:]: a for a in parser._actions if a.option_strings}
    points = []
    for values in itertools.product(*(vals for _, vals in axes)):
        settings = [(flag, value) for (flag, _), value in zip(axes, values, strict=True)]
        point_args = copy.copy(args)
        for flag, value in settings:
            action = actions[flag]
            try:
                converted = action.type(value) if callable(action.type) else value
            except (ValueError, argparse.ArgumentTypeError) as exc:
                raise FsenavError(f"--set {flag}: bad value {value!r} ({exc})") from None
            setattr(point_args, action.dest, converted)
        out = args.out / point_name(settings)
        print(f"grid point {point_name(settings)} -> {out}", flush=True)
        config = EvalConfig(
            method=args.method,
            split=args.split,
            out_dir=out,
            dataset_dir=args.dataset_dir,
            episodes=args.episodes,
            workers=args.workers,
            seg=args.seg,
            checkpoint=args.checkpoint,
            agent=agent_config(point_args),
            elevation=args.elevation,
        )
        _check_same_settings(out, config)
        points.append(grid_point(settings, run_evaluation(config)))
    best = best_point(points)
    if args.json:
        print(json.dumps({"best": best.name, "points": [dataclasses.asdict(p) for p in points]}))
        return 0
    print(grid_table(points, best))
    print(f"best: {best.name}")
    return 0
