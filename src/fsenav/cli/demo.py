"""``fsenav demo``: the main job of ``make demo``.

By default it runs the trained FSE agent (the committed policy and segmenter weights) on one
episode of the committed val split and records it; ``--tour`` instead walks an oracle through a
generated house (the simulator alone).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fsenav.cli.commands import command_help
from fsenav.cli.common import (
    SubParsers,
    add_field,
    add_world_argument,
    camera_size_text,
    config_default,
    positive_int,
    resolution,
)
from fsenav.cli.evaluate import (
    add_agent_arguments,
    add_noise_argument,
    add_seg_argument,
    agent_config,
)
from fsenav.core.observations import CameraConfig
from fsenav.demo.agent_demo import AgentDemoConfig
from fsenav.demo.house_tour import TourConfig
from fsenav.eval.methods import METHODS


def register(sub: SubParsers) -> None:
    parser = sub.add_parser("demo", help=command_help("demo"))
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    add_field(parser, "--method", AgentDemoConfig, "method", help=f"one of: {', '.join(METHODS)}")
    add_seg_argument(parser, AgentDemoConfig)
    add_agent_arguments(parser)
    add_field(
        parser, "--split", AgentDemoConfig, "split",
        help="split name of --dataset-dir, or a dataset folder",
    )  # fmt: skip
    add_field(parser, "--dataset-dir", AgentDemoConfig, "dataset_dir", type=Path)
    add_field(parser, "--episode", AgentDemoConfig, "episode", type=int)
    add_field(parser, "--checkpoint", AgentDemoConfig, "checkpoint", type=Path)
    add_field(parser, "--seed", AgentDemoConfig, "seed", type=int)
    add_noise_argument(parser, AgentDemoConfig)
    parser.add_argument(
        "--size",
        type=resolution,
        default=camera_size_text(CameraConfig()),
        help="frame WIDTHxHEIGHT of the camera (the agent's, or the tour's)",
    )
    parser.add_argument("--tour", action="store_true", help="an oracle tour of a house instead")
    add_field(parser, "--house-seed", TourConfig, "house_seed", type=int)
    add_world_argument(parser, "house generator of --tour", config_default(TourConfig, "world"))
    add_field(parser, "--max-steps", TourConfig, "max_steps", type=positive_int)
    parser.set_defaults(func=_demo)


def _demo(args: argparse.Namespace) -> int:
    camera = CameraConfig().with_size(*args.size)
    if args.tour:
        from fsenav.demo.house_tour import record_tour

        tour = TourConfig(
            house_seed=args.house_seed, world=args.world, camera=camera, max_steps=args.max_steps
        )
        print(json.dumps(record_tour(args.out, tour)))
        return 0
    from fsenav.demo.agent_demo import demo_provenance, run_agent_demo

    config = AgentDemoConfig(
        method=args.method,
        seg=args.seg,
        split=args.split,
        dataset_dir=args.dataset_dir,
        checkpoint=args.checkpoint,
        episode=args.episode,
        seed=args.seed,
        camera=camera,
        agent=agent_config(args),
        noise=args.noise,
    )
    print(demo_provenance(config).text(), flush=True)
    print(json.dumps(run_agent_demo(args.out, config)))
    return 0
