"""``fsenav headroom``: how much FSE's choice among the top-4 frontiers can matter in a world."""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from fsenav.cli.commands import command_help
from fsenav.cli.common import (
    SubParsers,
    add_field,
    add_floors_argument,
    add_world_argument,
    config_default,
    param_default,
    positive_int,
)
from fsenav.rl.global_env import EpisodeSourceConfig, GlobalEnvConfig
from fsenav.rl.headroom import HeadroomConfig, run_headroom


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "headroom",
        help=command_help("headroom"),
        description=(
            "Plays the global-policy training env (ground-truth segmentation, 160x120) with "
            "three fixed choosers of the long-term frontier: top1 (best cost-utility), random "
            "(a valid one at random) and oracle (the one nearest the goal by true geodesic "
            "distance, privileged; oracle-path: the one on the shortest true walk from the "
            "agent to the goal). oracle - top1 bounds what a learned policy can add."
        ),
    )
    parser.add_argument("--split", default="tune", help="house seed range (never val/test)")
    parser.add_argument("--houses", type=positive_int, default=20, help="houses generated")
    parser.add_argument(
        "--episodes-per-house", type=positive_int, default=6, help="episodes per house"
    )
    add_world_argument(parser, default=config_default(EpisodeSourceConfig, "world"))
    add_floors_argument(parser)
    add_field(parser, "--house-block", EpisodeSourceConfig, "seed", type=int)
    add_field(
        parser, "--method", GlobalEnvConfig, "method", choices=("fse", "semexp"),
        help="action space: fse's top-4 frontiers, or semexp's goal grid (no top1 there)",
    )  # fmt: skip
    parser.add_argument(
        "--choosers",
        help="comma-separated: top1,random,oracle,oracle-path (default: the first three; "
        "random,oracle for semexp; policy: added by --checkpoint)",
    )
    parser.add_argument(
        "--checkpoint", type=Path, metavar="PT", help="exported policy for the 'policy' chooser"
    )
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=param_default(run_headroom, "processes"),
        help="choosers played in parallel processes",
    )
    add_field(parser, "--seed", HeadroomConfig, "seed", type=int)
    add_field(
        parser, "--sim", HeadroomConfig, "sim", metavar="WORLD",
        help="the env played: render (the rendering env) or map (the map-level training env, "
        "no rendering: several times cheaper; ground truth only)",
    )  # fmt: skip
    parser.add_argument("--out", type=Path, help="also write the results here as JSON")
    parser.set_defaults(func=_headroom)


def _headroom(args: argparse.Namespace) -> int:
    from fsenav.core.errors import FsenavError
    from fsenav.io.atomic import write_json_atomic
    from fsenav.rl.global_env import (
        FORBIDDEN_SPLITS,
        TrainSplitError,
    )
    from fsenav.rl.headroom import (
        CHOOSERS,
        format_table,
        headroom_env,
    )
    from fsenav.rl.map_env import check_sim
    from fsenav.sim.houses import world_config

    sim = check_sim(args.sim, args.floors)
    semexp = args.method == "semexp"
    names = args.choosers or ("random,oracle" if semexp else "top1,random,oracle")
    choosers: tuple[Any, ...] = tuple(c.strip() for c in names.split(",") if c.strip())
    unknown = [c for c in choosers if c not in CHOOSERS]
    if unknown or not choosers:
        raise FsenavError(f"unknown chooser(s) {unknown}; known: {', '.join(CHOOSERS)}")
    if semexp and "top1" in choosers:
        raise FsenavError("--method semexp has no top1 chooser (its goal grid is not ranked)")
    if "policy" in choosers and args.checkpoint is None:
        raise FsenavError("the 'policy' chooser needs --checkpoint PATH (an exported policy.pt)")
    if args.checkpoint is not None:
        from fsenav.policy.checkpoint import load_policy

        methods = ("semexp",) if semexp else ("fse", "fse-no-frontier-map")
        load_policy(args.checkpoint, methods)  # fail early, one line
        if "policy" not in choosers:
            choosers = (*choosers, "policy")
    world_config(args.world, args.floors)  # a bad world or floors fails before any house
    source = EpisodeSourceConfig(
        split=args.split,
        num_scenes=args.houses,
        episodes_per_scene=args.episodes_per_house,
        world=args.world,
        floors=args.floors,
        seed=args.house_block,
    )
    if args.split in FORBIDDEN_SPLITS:
        raise TrainSplitError(f"the {args.split!r} split is for evaluation only; use tune or train")
    config = HeadroomConfig(
        env=headroom_env(source, GlobalEnvConfig.preset("cpu", args.method)),
        choosers=choosers,
        seed=args.seed,
        sim=sim,
        policy_checkpoint=str(args.checkpoint) if args.checkpoint is not None else None,
    )
    started = time.perf_counter()
    results = run_headroom(config, processes=args.workers)
    seconds = time.perf_counter() - started
    print(format_table(results))
    print(f"{seconds / 60:.1f} min with {args.workers} worker(s)")
    if args.out is not None:
        doc = {
            "split": args.split,
            "world": args.world,
            **({"floors": args.floors} if args.floors != 1 else {}),
            "method": args.method,
            **({"sim": sim} if sim != "render" else {}),
            "houses": args.houses,
            "episodes_per_house": args.episodes_per_house,
            "seed": args.seed,
            "workers": args.workers,
            "seconds": seconds,
            "results": [asdict(r) for r in results],
        }
        write_json_atomic(args.out, doc)
        print(json.dumps({"out": str(args.out)}))
    return 0
