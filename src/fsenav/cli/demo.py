"""``fsenav demo``: the main job of ``make demo``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fsenav.cli.common import SubParsers, positive_int, resolution


def register(sub: SubParsers) -> None:
    parser = sub.add_parser("demo", help="run the demo and write its video and pictures")
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    parser.add_argument("--house-seed", type=int, default=1_000_000, help="house generator seed")
    parser.add_argument("--size", type=resolution, default=(640, 480), help="frame WIDTHxHEIGHT")
    parser.add_argument("--max-steps", type=positive_int, default=400, help="step budget")
    parser.set_defaults(func=_demo)


def _demo(args: argparse.Namespace) -> int:
    from fsenav.demo.house_tour import TourConfig, record_tour

    width, height = args.size
    config = TourConfig(
        house_seed=args.house_seed, width_px=width, height_px=height, max_steps=args.max_steps
    )
    summary = record_tour(args.out, config)
    print(json.dumps(summary))
    return 0
