"""``fsenav train``: train a global policy with MaskablePPO."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from fsenav.cli.commands import command_help
from fsenav.cli.common import (
    SubParsers,
    add_field,
    add_floors_argument,
    add_world_argument,
    config_default,
    config_doc,
    positive_int,
)
from fsenav.core.errors import FsenavError
from fsenav.policy.policy_io import METHODS
from fsenav.rl.global_env import EnvPreset, EpisodeSourceConfig, GlobalEnvConfig
from fsenav.rl.imitation import ImitationConfig
from fsenav.rl.map_env import PerceptionNoiseConfig, check_sim
from fsenav.rl.train import PPOConfig, TrainConfig
from fsenav.sim.houses import world_config

PRESETS: tuple[EnvPreset, ...] = ("paper", "cpu", "debug")


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "train",
        help=command_help("train"),
        description=(
            "Writes OUT/checkpoints (resumable), OUT/logs (TensorBoard), OUT/policy.pt (fp16 "
            "export) and OUT/curves.png. Frames are low-level simulator steps."
        ),
    )
    parser.add_argument(
        "--method", required=True, choices=METHODS, help="the learned global policy to train"
    )
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    add_field(parser, "--preset", TrainConfig, "preset", choices=PRESETS)
    add_field(parser, "--frames", TrainConfig, "frames", type=positive_int)
    add_field(parser, "--workers", TrainConfig, "workers", type=positive_int)
    parser.add_argument("--resume", action="store_true", help="continue OUT's latest checkpoint")
    add_field(parser, "--seed", TrainConfig, "seed", type=int)
    add_field(parser, "--checkpoint-every", TrainConfig, "checkpoint_every", type=positive_int)
    add_field(
        parser, "--dataset-dir", EpisodeSourceConfig, "dataset_dir", type=Path,
        help="dataset folder holding the training split (default: houses generated in memory)",
    )  # fmt: skip
    add_field(parser, "--split", EpisodeSourceConfig, "split")
    houses = {name: GlobalEnvConfig.preset(name).episodes.num_scenes for name in PRESETS}
    parser.add_argument(
        "--houses",
        type=positive_int,
        help="houses generated when there is no --dataset-dir (default: the preset's: "
        + ", ".join(f"{n} {name}" for name, n in houses.items())
        + ")",
    )
    world = config_default(EpisodeSourceConfig, "world")
    add_world_argument(parser, "house generator when there is no --dataset-dir", world)
    add_floors_argument(parser)
    add_field(
        parser, "--imitation", ImitationConfig, "decisions", type=int, metavar="N",
        help="fresh runs: first clone N oracle frontier decisions, then PPO (0: pure PPO)",
    )  # fmt: skip
    add_field(
        parser, "--imitation-temperature", ImitationConfig, "label_temperature_m", type=float,
        metavar="M",
        help="clone soft targets softmax(-(d - d_min) / M) over the candidates' goal distances "
        "in metres instead of the oracle's single choice (0: single choice)",
    )  # fmt: skip
    add_field(
        parser, "--imitation-holdout", ImitationConfig, "holdout_split",
        choices=("random", "tail"),
        help="decisions kept out of the cloning to report on: a random 10%%, or the last 10%% "
        "collected (whole episodes the fit never saw)",
    )  # fmt: skip
    parser.add_argument(
        "--candidate-context",
        action="store_true",
        help="fse only: score each frontier from the map around it (a head beside the paper's "
        "network, fsenav.policy.candidate_context)",
    )
    add_field(
        parser, "--sim", TrainConfig, "sim", metavar="WORLD",
        help="training world: render (the rendering env; the default for now, as no policy is "
        "trained on map yet) or map (the map-level env: no rendering, a 2-D visibility sweep)",
    )  # fmt: skip
    parser.add_argument(
        "--perception-noise",
        type=Path,
        metavar="SEG_EVAL_JSON",
        help="map world only: segmentation errors at the per-frame rates a `fsenav seg eval "
        "--json` output measured (its perception_noise: goal miss rate, false-positive rate); "
        "default: none",
    )
    ppo = parser.add_argument_group(
        "PPO settings of a fresh run (default: the preset's; a resumed run keeps its saved ones)"
    )
    for flag, name, kind in _PPO_FLAGS:
        ppo.add_argument(
            flag,
            dest=name,
            type=kind,
            metavar="N" if kind is positive_int else "VALUE",
            help=config_doc(PPOConfig, name),
        )
    ppo.add_argument(
        "--normalize-reward",
        dest="normalize_reward",
        action="store_const",
        const=True,
        help=config_doc(PPOConfig, "normalize_reward"),
    )
    add_field(parser, "--device", TrainConfig, "device")
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="the --workers envs as Ray actors on the cluster at ADDRESS (HOST:PORT), the "
        "learner here; alone: a local Ray",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=_train)


_PPO_FLAGS: tuple[tuple[str, str, Callable[[str], Any]], ...] = (
    ("--n-steps", "n_steps", positive_int),
    ("--minibatches", "num_minibatches", positive_int),
    ("--learning-rate", "learning_rate", float),
    ("--epochs", "n_epochs", positive_int),
    ("--gamma", "gamma", float),
    ("--gae-lambda", "gae_lambda", float),
    ("--ent-coef", "ent_coef", float),
)
"""PPO fields ``fsenav train`` can set over the preset's: ``(flag, field, type)`` (and
``--normalize-reward``)."""


def ppo_overrides(args: argparse.Namespace, preset: PPOConfig) -> PPOConfig:
    """``preset`` with the PPO flags given on the command line.

    Raises:
        FsenavError: a PPO flag with ``--resume`` (a resumed run keeps its saved settings), or
            a non-positive learning rate, a discount or GAE lambda outside [0, 1] or a negative
            entropy coefficient (one line).
    """
    names = {name: flag for flag, name, _ in _PPO_FLAGS} | {
        "normalize_reward": "--normalize-reward"
    }
    given: dict[str, Any] = {
        name: getattr(args, name) for name in names if getattr(args, name, None) is not None
    }
    if given and args.resume:
        flags = ", ".join(flag for name, flag in names.items() if name in given)
        raise FsenavError(
            f"{flags}: a resumed run keeps the PPO settings saved in its config.json; "
            "start a new --out to change them"
        )
    if given.get("learning_rate", 1.0) <= 0:
        raise FsenavError(f"--learning-rate must be > 0, got {given['learning_rate']}")
    for name, flag in (("gamma", "--gamma"), ("gae_lambda", "--gae-lambda")):
        if not 0.0 <= given.get(name, 0.5) <= 1.0:
            raise FsenavError(f"{flag} must be in [0, 1], got {given[name]}")
    if given.get("ent_coef", 0.0) < 0:
        raise FsenavError(f"--ent-coef must be >= 0, got {given['ent_coef']}")
    return replace(preset, **given)


def measured_noise(path: Path) -> PerceptionNoiseConfig:
    """The perception noise of a ``fsenav seg eval --json`` output (its last line).

    Raises:
        FsenavError: no such file, no JSON last line, or no measured rates in it (one line).
    """
    try:
        lines = [line for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]
        report = json.loads(lines[-1]) if lines else None
    except OSError as err:
        raise FsenavError(f"--perception-noise {path}: {err.strerror}") from None
    except json.JSONDecodeError:
        report = None
    rates = report.get("perception_noise") if isinstance(report, dict) else None
    miss = rates.get("goal_miss_rate") if isinstance(rates, dict) else None
    false = rates.get("false_positive_rate") if isinstance(rates, dict) else None
    if not isinstance(miss, float | int) or not isinstance(false, float | int):
        raise FsenavError(
            f"--perception-noise {path}: expected the last line of `fsenav seg eval --json` "
            "with perception_noise rates (goal_miss_rate, false_positive_rate)"
        )
    return PerceptionNoiseConfig(goal_miss_rate=float(miss), false_positive_rate=float(false))


def _train(args: argparse.Namespace) -> int:
    from fsenav.rl.train import train

    if args.imitation < 0:
        raise FsenavError(f"--imitation must be >= 0, got {args.imitation}")
    if args.imitation_temperature < 0:
        raise FsenavError(
            f"--imitation-temperature must be >= 0 metres, got {args.imitation_temperature}"
        )

    sim = check_sim(args.sim, args.floors)
    world_config(args.world, args.floors)  # a bad world or floors fails before any house
    default = GlobalEnvConfig.preset(args.preset, args.method).episodes
    episodes = replace(
        default,
        dataset_dir=str(args.dataset_dir) if args.dataset_dir is not None else None,
        split=args.split,
        num_scenes=args.houses if args.houses is not None else default.num_scenes,
        world=args.world,
        floors=args.floors,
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
        sim=args.sim,
        progress=not args.no_progress,
        imitation=ImitationConfig(
            decisions=args.imitation,
            label_temperature_m=args.imitation_temperature,
            holdout_split=args.imitation_holdout,
        ),
    )
    config = replace(config, ppo=ppo_overrides(args, config.ppo))
    if args.perception_noise is not None:
        if sim != "map":
            raise FsenavError("--perception-noise: only the map-level world (--sim map) has it")
        noise = measured_noise(args.perception_noise)
        config = replace(config, map_env=replace(config.map_env, noise=noise))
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
