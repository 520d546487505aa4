"""``fsenav dataset``: generate houses and ObjectNav-v1 episode splits."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from tqdm import tqdm

from fsenav.cli.commands import command_help
from fsenav.cli.common import (
    SubParsers,
    add_floors_argument,
    add_world_argument,
    positive_int,
    world_names_text,
)


def register(sub: SubParsers) -> None:
    parser = sub.add_parser("dataset", help=command_help("dataset"))
    verbs = parser.add_subparsers(dest="dataset_command", required=True, metavar="VERB")

    gen = verbs.add_parser(
        "generate",
        help="write an ObjectNav-v1 split: DIR/<split>/<split>.json.gz + content/ + scenes.json",
    )
    gen.add_argument("--split", required=True, help="train, val, ... (fixes the house seed range)")
    gen.add_argument("--houses", type=positive_int, required=True, help="houses in the split")
    gen.add_argument(
        "--episodes-per-house", type=positive_int, required=True, help="episodes per house"
    )
    gen.add_argument("--seed", type=int, default=0, help="block of house seeds within the split")
    gen.add_argument("--out", type=Path, required=True, help="dataset folder DIR")
    add_world_argument(gen)
    add_floors_argument(gen)
    gen.add_argument(
        "--save-glb",
        action="store_true",
        help="also write DIR/scenes/<scene>.glb (by default houses regenerate from their seeds)",
    )
    gen.set_defaults(func=_generate)

    stats = verbs.add_parser(
        "stats",
        help="per-split statistics of houses and episodes (areas, rooms, objects, goals, "
        "geodesic distances)",
    )
    stats.add_argument("--split", required=True, help="split name of --dataset-dir")
    stats.add_argument(
        "--dataset-dir",
        type=Path,
        help="dataset folder DIR (DIR/<split>/...; default: the one `fsenav eval` reads)",
    )
    stats.add_argument(
        "--world",
        help=f"regenerate the houses in this world instead of the manifest's: {world_names_text()}",
    )
    stats.add_argument("--json", action="store_true", help="print the figures as one JSON line")
    stats.set_defaults(func=_stats)

    scenes = verbs.add_parser("scenes", help="export generated houses as .glb + semantic JSON")
    scenes.add_argument("--split", default="train", help="split whose house seeds to use")
    scenes.add_argument("--houses", type=positive_int, default=1, help="number of houses")
    scenes.add_argument("--seed", type=int, default=0, help="block of house seeds within the split")
    scenes.add_argument("--out", type=Path, required=True, help="output folder")
    add_world_argument(scenes)
    add_floors_argument(scenes)
    scenes.set_defaults(func=_scenes)


def _generate(args: argparse.Namespace) -> int:
    from fsenav.sim.episode_generation import generate_split
    from fsenav.sim.episodes import scene_seeds
    from fsenav.sim.houses import world_config

    scene_seeds(args.split, args.houses, args.seed)  # bad split or seed: fail before any output
    world_config(args.world, args.floors)  # likewise an unknown world or floor count
    bar = tqdm(total=args.houses, desc=f"split {args.split}", unit="house")

    def progress(done: int, total: int, scene_id: str) -> None:
        bar.set_postfix_str(scene_id)
        bar.update(done - bar.n)

    try:
        summary = generate_split(
            args.split,
            args.houses,
            args.episodes_per_house,
            args.seed,
            args.out,
            save_glb=args.save_glb,
            progress=progress,
            world=args.world,
            floors=args.floors,
        )
    finally:
        bar.close()
    report: dict[str, Any] = {
        "split": summary.split,
        "world": args.world,
        **({"floors": args.floors} if args.floors != 1 else {}),
        "folder": str(summary.folder),
        "scenes": len(summary.scene_ids),
        "episodes": summary.num_episodes,
        "episodes_per_category": summary.episodes_per_category,
        "seconds": round(summary.seconds, 2),
    }
    print(json.dumps(report))
    return 0


def _stats(args: argparse.Namespace) -> int:
    from fsenav.eval.runner import DEFAULT_DATASET_DIR
    from fsenav.sim.dataset_stats import format_stats, split_stats
    from fsenav.sim.houses import world_config

    if args.world is not None:
        world_config(args.world)  # an unknown world fails before any file is read
    dataset_dir = args.dataset_dir if args.dataset_dir is not None else DEFAULT_DATASET_DIR
    stats = split_stats(dataset_dir, args.split, args.world)
    print(json.dumps(stats) if args.json else format_stats(stats))
    return 0


def _scenes(args: argparse.Namespace) -> int:
    from fsenav.sim.episodes import scene_id_for_seed, scene_seeds
    from fsenav.sim.gltf_io import save_scene
    from fsenav.sim.houses import generate_house, world_config

    seeds = scene_seeds(args.split, args.houses, args.seed)
    config = world_config(args.world, args.floors)
    for house_seed in tqdm(seeds, desc="houses", unit="house"):
        scene_id = scene_id_for_seed(house_seed)
        scene = generate_house(house_seed, config, scene_id=scene_id)
        save_scene(scene, args.out / f"{scene_id}.glb")
    print(json.dumps({"out": str(args.out), "scenes": len(seeds)}))
    return 0
