"""``fsenav train``: train a global policy with MaskablePPO, or plot a run's learning curves."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from fsenav.cli.common import SubParsers, add_world_argument, positive_int
from fsenav.core.errors import FsenavError


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "train",
        help="train fse / semexp / fse-no-frontier-map (MaskablePPO), or --plot a run",
        description=(
            "Writes OUT/checkpoints (resumable), OUT/logs (TensorBoard), OUT/policy.pt (fp16 "
            "export) and OUT/curves.png. Frames are low-level simulator steps."
        ),
    )
    parser.add_argument("--method", choices=("fse", "semexp", "fse-no-frontier-map"))
    parser.add_argument("--frames", type=positive_int, default=100_000, help="frame budget")
    parser.add_argument("--workers", type=positive_int, default=2, help="env subprocesses")
    parser.add_argument("--out", type=Path, help="output folder")
    parser.add_argument("--preset", choices=("paper", "cpu", "debug"), default="cpu")
    parser.add_argument("--resume", action="store_true", help="continue OUT's latest checkpoint")
    parser.add_argument("--seed", type=int, default=0, help="run seed")
    parser.add_argument(
        "--checkpoint-every", type=positive_int, default=10, help="updates between checkpoints"
    )
    parser.add_argument("--dataset", type=Path, help="dataset folder with the training split")
    parser.add_argument("--split", default="train", help="training split (never val/test)")
    parser.add_argument(
        "--scenes", type=positive_int, default=40, help="houses generated when no --dataset"
    )
    add_world_argument(parser, "house generator when no --dataset")
    parser.add_argument(
        "--imitation",
        type=int,
        default=0,
        metavar="N",
        help="fresh runs: first clone N oracle frontier decisions, then PPO (0: pure PPO)",
    )
    parser.add_argument(
        "--imitation-temperature",
        type=float,
        default=0.0,
        metavar="M",
        help="clone soft targets softmax(-(d - d_min) / M) over the candidates' goal distances "
        "in metres instead of the oracle's single choice (0: single choice)",
    )
    parser.add_argument(
        "--imitation-holdout",
        choices=("random", "tail"),
        default="random",
        help="decisions kept out of the cloning to report on: a random 10%%, or the last 10%% "
        "collected (whole episodes the fit never saw)",
    )
    parser.add_argument(
        "--candidate-context",
        action="store_true",
        help="fse only: score each frontier from the map around it (a head beside the paper's "
        "network, fsenav.policy.candidate_context)",
    )
    parser.add_argument("--device", default="cpu", help="learner device: cpu, auto, cuda:0")
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="the --workers envs as Ray actors on the cluster at ADDRESS (HOST:PORT), the "
        "learner here; alone: a local Ray",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--plot",
        type=Path,
        nargs="+",
        metavar="DIR",
        help="only plot: DIR/curves.png, or several runs on shared axes into --plot-out",
    )
    parser.add_argument("--plot-out", type=Path, metavar="PNG", help="where --plot writes")
    parser.set_defaults(func=_train)


def _train(args: argparse.Namespace) -> int:
    if args.plot is not None:
        from fsenav.rl.curves import plot_learning_curves

        for run_dir in args.plot:
            if not (run_dir / "monitor").is_dir():
                raise FsenavError(f"{run_dir}: not a training folder (no monitor/ inside)")
        print(plot_learning_curves(args.plot, args.plot_out))
        return 0
    if args.method is None or args.out is None:
        raise FsenavError("fsenav train needs --method and --out (or --plot DIR)")
    from fsenav.rl.global_env import EpisodeSourceConfig, GlobalEnvConfig
    from fsenav.rl.imitation import ImitationConfig
    from fsenav.rl.train import TrainConfig, train

    if args.imitation < 0:
        raise FsenavError(f"--imitation must be >= 0, got {args.imitation}")
    if args.imitation_temperature < 0:
        raise FsenavError(
            f"--imitation-temperature must be >= 0 metres, got {args.imitation_temperature}"
        )

    default = GlobalEnvConfig.preset(args.preset, args.method).episodes
    episodes = EpisodeSourceConfig(
        dataset_dir=str(args.dataset) if args.dataset is not None else None,
        split=args.split,
        num_scenes=args.scenes if args.preset != "debug" else default.num_scenes,
        episodes_per_scene=default.episodes_per_scene,
        seed=default.seed,
        world=args.world,
    )
    config = TrainConfig.from_preset(
        args.method,
        args.preset,
        episodes,
        frames=args.frames,
        workers=args.workers,
        out_dir=str(args.out),
        seed=args.seed,
        checkpoint_every=args.checkpoint_every,
        device=args.device,
        progress=not args.no_progress,
        imitation=ImitationConfig(
            decisions=args.imitation,
            label_temperature_m=args.imitation_temperature,
            holdout_split=args.imitation_holdout,
        ),
    )
    if args.candidate_context:
        net = config.net.with_candidate_context(config.env.input_cell_m)
        config = replace(config, net=net)
    if args.ray is not None:
        from fsenav.rl.ray_vec_env import train_on_ray

        state = train_on_ray(config, args.ray, resume=args.resume)
    else:
        state = train(config, resume=args.resume)
    print(json.dumps({"out": str(args.out), "frames": state.frames_done, "updates": state.updates}))
    return 0
