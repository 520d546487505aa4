"""``fsenav eval``: run a method over a split and write per-episode results and tables."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fsenav.cli.common import SubParsers, positive_int


def register(sub: SubParsers) -> None:
    from fsenav.eval.methods import METHODS

    parser = sub.add_parser(
        "eval",
        help="evaluate a method: OUT/episodes.jsonl, OUT/summary.json, OUT/results.md",
        description="Resumable: episodes already in OUT/episodes.jsonl are skipped.",
    )
    parser.add_argument("--method", required=True, help=f"one of: {', '.join(METHODS)}")
    parser.add_argument(
        "--split", default="val", help="split name of the committed dataset, or a dataset folder"
    )
    parser.add_argument(
        "--dataset-dir", type=Path, default=Path("data/objectnav"), help="for bare split names"
    )
    parser.add_argument("--episodes", type=positive_int, help="only the first N episodes")
    parser.add_argument("--workers", type=positive_int, default=2, help="parallel processes")
    parser.add_argument(
        "--seg",
        help="segmenter: gt, learned, FILE.pt, module:fn (default: learned for learned policies)",
    )
    parser.add_argument("--video", action="store_true", help="an MP4 per episode in OUT/videos")
    parser.add_argument("--seed", type=int, default=0, help="run seed")
    parser.add_argument(
        "--checkpoint",
        type=Path,
        help="policy checkpoint of fse/semexp/fse-no-frontier-map (default: the committed one "
        "of the dataset's world)",
    )
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="episodes as Ray tasks on the cluster at ADDRESS (HOST:PORT); alone: a local Ray "
        "of --workers CPUs",
    )
    parser.set_defaults(func=_eval)


def _eval(args: argparse.Namespace) -> int:
    from fsenav.eval.methods import LEARNED, default_segmenter, learned_selector
    from fsenav.eval.runner import EvalConfig, resolve_checkpoint, resolve_split, run_evaluation

    config = EvalConfig(
        method=args.method,
        split=args.split,
        out_dir=args.out,
        dataset_dir=args.dataset_dir,
        episodes=args.episodes,
        workers=args.workers,
        seg=args.seg if args.seg is not None else default_segmenter(args.method),
        video=args.video,
        seed=args.seed,
        checkpoint=args.checkpoint,
    )
    if args.method in LEARNED:  # fail here, in one line, not in every worker
        dataset_dir, split = resolve_split(args.split, args.dataset_dir)
        checkpoint = resolve_checkpoint(config, dataset_dir, split)
        learned_selector(args.method, checkpoint)
        print(f"{args.method}: policy {checkpoint}", flush=True)
    if args.ray is not None:
        from fsenav.eval.ray_runner import run_evaluation_on_ray

        summary = run_evaluation_on_ray(config, args.ray)
    else:
        summary = run_evaluation(config)
    keys = ("method", "episodes", "success", "spl", "soft_spl", "distance_to_goal")
    print(json.dumps({k: summary[k] for k in keys}))
    return 0
