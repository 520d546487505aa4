"""``fsenav headroom``: how much FSE's choice among the top-4 frontiers can matter in a world."""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path

from fsenav.cli.common import SubParsers, add_world_argument, positive_int


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "headroom",
        help="top-1 / random / oracle frontier choosers: what a global policy can win in a world",
        description=(
            "Plays the global-policy training env (ground-truth segmentation, 160x120) with "
            "three fixed choosers of the long-term frontier: top1 (best cost-utility), random "
            "(a valid one at random) and oracle (the one nearest the goal by true geodesic "
            "distance, privileged). oracle - top1 bounds what a learned policy can add."
        ),
    )
    parser.add_argument("--split", default="tune", help="house seed range (never val/test)")
    parser.add_argument("--scenes", type=positive_int, default=20, help="houses generated")
    parser.add_argument(
        "--episodes-per-scene", type=positive_int, default=6, help="episodes per house"
    )
    add_world_argument(parser)
    parser.add_argument(
        "--choosers",
        default="top1,random,oracle",
        help="comma-separated: top1,random,oracle (policy: added by --policy)",
    )
    parser.add_argument(
        "--policy", type=Path, metavar="PT", help="exported policy for the 'policy' chooser"
    )
    parser.add_argument("--processes", type=positive_int, default=2, help="choosers in parallel")
    parser.add_argument("--seed", type=int, default=0, help="seed of resets and random choices")
    parser.add_argument("--out", type=Path, help="also write the results here as JSON")
    parser.set_defaults(func=_headroom)


def _headroom(args: argparse.Namespace) -> int:
    from fsenav.core.errors import FsenavError
    from fsenav.io.atomic import write_json_atomic
    from fsenav.rl.global_env import FORBIDDEN_SPLITS, EpisodeSourceConfig, TrainSplitError
    from fsenav.rl.headroom import (
        CHOOSERS,
        HeadroomConfig,
        format_table,
        headroom_env,
        run_headroom,
    )
    from fsenav.sim.houses import world_config

    choosers = tuple(c.strip() for c in args.choosers.split(",") if c.strip())
    unknown = [c for c in choosers if c not in CHOOSERS]
    if unknown or not choosers:
        raise FsenavError(f"unknown chooser(s) {unknown}; known: {', '.join(CHOOSERS)}")
    if "policy" in choosers and args.policy is None:
        raise FsenavError("the 'policy' chooser needs --policy PATH (an exported policy.pt)")
    if args.policy is not None:
        from fsenav.rl.checkpoint import load_policy

        load_policy(args.policy, ("fse", "fse-no-frontier-map"))  # fail early, one line
        if "policy" not in choosers:
            choosers = (*choosers, "policy")
    world_config(args.world)  # an unknown world fails before any house is built
    source = EpisodeSourceConfig(
        split=args.split,
        num_scenes=args.scenes,
        episodes_per_scene=args.episodes_per_scene,
        world=args.world,
    )
    if args.split in FORBIDDEN_SPLITS:
        raise TrainSplitError(f"the {args.split!r} split is for evaluation only; use tune or train")
    config = HeadroomConfig(
        env=headroom_env(source),
        choosers=choosers,
        seed=args.seed,
        policy_checkpoint=str(args.policy) if args.policy is not None else None,
    )
    started = time.perf_counter()
    results = run_headroom(config, processes=args.processes)
    seconds = time.perf_counter() - started
    print(format_table(results))
    print(f"{seconds / 60:.1f} min with {args.processes} process(es)")
    if args.out is not None:
        doc = {
            "split": args.split,
            "world": args.world,
            "scenes": args.scenes,
            "episodes_per_scene": args.episodes_per_scene,
            "seed": args.seed,
            "processes": args.processes,
            "seconds": seconds,
            "results": [asdict(r) for r in results],
        }
        write_json_atomic(args.out, doc)
        print(json.dumps({"out": str(args.out)}))
    return 0
