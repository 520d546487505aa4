"""``fsenav demo``: the main job of ``make demo``.

By default it runs the trained FSE agent (the committed policy and segmenter weights) on one
episode of the committed val split and records it; ``--tour`` instead walks an oracle through a
generated house (the simulator alone).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fsenav.cli.common import SubParsers, positive_int, resolution


def register(sub: SubParsers) -> None:
    from fsenav.eval.methods import METHODS

    parser = sub.add_parser(
        "demo", help="run the agent on a val episode; write video, maps, metrics"
    )
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    parser.add_argument("--method", default="fse", help=f"one of: {', '.join(METHODS)}")
    parser.add_argument(
        "--seg",
        help="segmenter: gt, learned, FILE.pt, module:fn (default: learned for learned policies)",
    )
    parser.add_argument(
        "--split", default="val", help="split of the committed dataset, or a folder"
    )
    parser.add_argument("--episode", type=int, default=45, help="episode index within the split")
    parser.add_argument("--size", type=resolution, default=(640, 480), help="frame WIDTHxHEIGHT")
    parser.add_argument("--tour", action="store_true", help="an oracle tour of a house instead")
    parser.add_argument("--house-seed", type=int, default=1_000_000, help="house of the tour")
    parser.add_argument(
        "--max-steps", type=positive_int, default=400, help="step budget of the tour"
    )
    parser.set_defaults(func=_demo)


def _demo(args: argparse.Namespace) -> int:
    width, height = args.size
    if args.tour:
        from fsenav.demo.house_tour import TourConfig, record_tour

        tour = TourConfig(
            house_seed=args.house_seed, width_px=width, height_px=height, max_steps=args.max_steps
        )
        print(json.dumps(record_tour(args.out, tour)))
        return 0
    from fsenav.demo.agent_demo import AgentDemoConfig, run_agent_demo
    from fsenav.eval.methods import default_segmenter

    config = AgentDemoConfig(
        method=args.method,
        seg=args.seg if args.seg is not None else default_segmenter(args.method),
        split=args.split,
        episode=args.episode,
        width_px=width,
        height_px=height,
    )
    print(json.dumps(run_agent_demo(args.out, config)))
    return 0
