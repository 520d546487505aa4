"""``fsenav eval``: run a method over a split and write per-episode results and tables."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from fsenav.agent import AgentConfig
from fsenav.cli.commands import command_help
from fsenav.cli.common import SubParsers, add_field, non_negative_int, positive_int
from fsenav.eval.methods import METHODS
from fsenav.eval.runner import EvalConfig
from fsenav.mapping import DepthFilterConfig, MapperConfig
from fsenav.mapping.floors import FloorConfig
from fsenav.sim.noise import NOISE_PRESETS
from fsenav.verification import VerifyConfig


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "eval",
        help=command_help("eval"),
        description="Resumable: episodes already in OUT/episodes.jsonl are skipped.",
    )
    parser.add_argument("--method", required=True, help=f"one of: {', '.join(METHODS)}")
    parser.add_argument(
        "--split", default="val", help="split name of --dataset-dir, or a dataset folder"
    )
    add_field(parser, "--dataset-dir", EvalConfig, "dataset_dir", type=Path)
    add_field(parser, "--episodes", EvalConfig, "episodes", type=positive_int)
    add_field(parser, "--workers", EvalConfig, "workers", type=positive_int)
    add_seg_argument(parser, EvalConfig)
    add_agent_arguments(parser)
    add_noise_argument(parser, EvalConfig)
    add_field(parser, "--video", EvalConfig, "video", action="store_true")
    add_field(parser, "--elevation", EvalConfig, "elevation", action="store_true")
    add_field(parser, "--seed", EvalConfig, "seed", type=int)
    add_field(parser, "--checkpoint", EvalConfig, "checkpoint", type=Path)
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


def add_seg_argument(parser: argparse.ArgumentParser, config: type) -> None:
    """``--seg SPEC``: the segmenter of every map-based method (``config.seg``'s default)."""
    add_field(
        parser, "--seg", config, "seg",
        help="segmenter of every map-based method: learned (the committed RGB-D network "
        "trained in the episodes' world, else the simple world's), gt (ground truth), FILE.pt "
        "or module:fn",
    )  # fmt: skip


def add_noise_argument(parser: argparse.ArgumentParser, config: type) -> None:
    """``--noise PRESET``: the simulator's noise (``config.noise``'s default); an unknown name
    is a one-line usage error listing the presets."""
    add_field(
        parser, "--noise", config, "noise", choices=tuple(NOISE_PRESETS), metavar="PRESET",
        help=f"simulator noise preset, seeded per episode: {', '.join(NOISE_PRESETS)} "
        "(robot = LoCoBot actuation + RealSense D455 depth + odometry drift)",
    )  # fmt: skip


def add_agent_arguments(parser: argparse.ArgumentParser) -> None:
    """The agent's evidence and verification settings as flags (defaults: the configs').

    ``--category-min-frames``, ``--category-score-threshold`` (:class:`MapperConfig`),
    ``--target-min-cells`` (:class:`AgentConfig`), ``--verify`` / ``--no-verify`` and one
    ``--verify-NAME`` per other field of :class:`VerifyConfig`, ``--depth-filter`` /
    ``--no-depth-filter`` (:class:`DepthFilterConfig`), ``--new-storey-after-steps``
    (:class:`FloorConfig`, used only with ``--elevation``); :func:`agent_config` reads them.
    """
    add_field(parser, "--category-min-frames", MapperConfig, "category_min_frames", type=int)
    add_field(
        parser, "--category-score-threshold", MapperConfig, "category_score_threshold", type=float
    )
    add_field(parser, "--target-min-cells", AgentConfig, "target_min_cells", type=positive_int)
    add_field(parser, "--verify", VerifyConfig, "enabled", action=argparse.BooleanOptionalAction)
    for f in dataclasses.fields(VerifyConfig):
        if f.name != "enabled":
            flag = "--verify-" + f.name.replace("_", "-")
            kind = int if f.type in (int, "int") else float
            add_field(parser, flag, VerifyConfig, f.name, type=kind, dest=f"verify_{f.name}")
    add_field(
        parser, "--depth-filter", DepthFilterConfig, "enabled", dest="depth_filter",
        action=argparse.BooleanOptionalAction,
        help="drop isolated depth readings (a stereo camera's flying pixels) before mapping",
    )  # fmt: skip
    add_field(
        parser, "--new-storey-after-steps", FloorConfig, "new_storey_after_steps",
        type=non_negative_int,
        help="steps on a storey after which seen stairs to a storey never entered come before "
        "its frontiers (with --elevation)",
    )  # fmt: skip


def agent_config(args: argparse.Namespace) -> AgentConfig:
    """The :class:`AgentConfig` that :func:`add_agent_arguments`'s flags describe.

    Raises:
        MapperConfigError, VerifyConfigError: an evidence or verification setting out of its
            range (the message names it).
    """
    base = AgentConfig()
    verify = VerifyConfig(
        enabled=args.verify,
        **{
            f.name: getattr(args, f"verify_{f.name}")
            for f in dataclasses.fields(VerifyConfig)
            if f.name != "enabled"
        },
    )
    mapper = dataclasses.replace(
        base.mapper,
        category_min_frames=args.category_min_frames,
        category_score_threshold=args.category_score_threshold,
    )
    depth_filter = dataclasses.replace(base.depth_filter, enabled=args.depth_filter)
    floors = dataclasses.replace(base.floors, new_storey_after_steps=args.new_storey_after_steps)
    return dataclasses.replace(
        base,
        mapper=mapper,
        target_min_cells=args.target_min_cells,
        verify=verify,
        depth_filter=depth_filter,
        floors=floors,
    )


def _eval(args: argparse.Namespace) -> int:
    from fsenav.eval.methods import LEARNED, learned_selector
    from fsenav.eval.provenance import run_provenance
    from fsenav.eval.runner import dataset_world, resolve_checkpoint, resolve_split, run_evaluation

    config = EvalConfig(
        method=args.method,
        split=args.split,
        out_dir=args.out,
        dataset_dir=args.dataset_dir,
        episodes=args.episodes,
        workers=args.workers,
        seg=args.seg,
        video=args.video,
        seed=args.seed,
        checkpoint=args.checkpoint,
        agent=agent_config(args),
        noise=args.noise,
        elevation=args.elevation,
    )
    if args.method in LEARNED:  # fail here, in one line, not in every worker
        dataset_dir, split = resolve_split(args.split, args.dataset_dir)
        checkpoint = resolve_checkpoint(config, dataset_dir, split)
        learned_selector(args.method, checkpoint)
        print(f"{args.method}: policy {checkpoint}", flush=True)
        world = dataset_world(dataset_dir, split)
        print(run_provenance(args.method, args.seg, checkpoint, world).text(), flush=True)
    if args.ray is not None:
        from fsenav.eval.ray_runner import run_evaluation_on_ray

        summary = run_evaluation_on_ray(config, args.ray)
    else:
        summary = run_evaluation(config)
    keys = ("method", "episodes", "success", "spl", "soft_spl", "distance_to_goal")
    print(json.dumps({k: summary[k] for k in keys}))
    return 0
