"""``fsenav bench``: speed figures of this machine, printed as a table or one JSON object."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from fsenav.bench.agent_bench import AgentBenchConfig
from fsenav.bench.policy_bench import benchmark_policy
from fsenav.bench.ros_bench import RosBenchConfig
from fsenav.bench.seg_bench import benchmark_segmenter
from fsenav.bench.sim_bench import SimBenchConfig
from fsenav.bench.train_bench import TrainBenchConfig
from fsenav.cli.commands import command_help
from fsenav.cli.common import (
    SubParsers,
    add_field,
    add_world_argument,
    config_default,
    param_default,
    positive_int,
    resolution,
    size_text,
)
from fsenav.core.errors import FsenavError
from fsenav.perception.rednet import RedNetConfig
from fsenav.rl.global_env import GlobalEnvConfig

NET_PRESETS = ("cpu", "paper")
"""Presets of the global policy's network and env."""
SEG_PRESETS = RedNetConfig.preset_names()
"""Presets of the segmenter's network."""


def register(sub: SubParsers) -> None:
    parser = sub.add_parser("bench", help=command_help("bench"))
    targets = parser.add_subparsers(dest="bench_target", required=True, metavar="TARGET")
    sim = targets.add_parser("sim", help="house generation, rendering, env.step")
    add_field(sim, "--houses", SimBenchConfig, "houses", type=positive_int)
    add_field(sim, "--frames", SimBenchConfig, "frames", type=positive_int)
    add_field(sim, "--env-steps", SimBenchConfig, "env_steps", type=positive_int)
    add_world_argument(sim, default=config_default(SimBenchConfig, "world"))
    add_field(sim, "--floors", SimBenchConfig, "floors", type=positive_int)
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.set_defaults(func=_bench_sim)
    agent = targets.add_parser("agent", help="mapper, frontiers, planner, whole act() calls")
    add_field(agent, "--episodes", AgentBenchConfig, "episodes", type=positive_int)
    add_field(agent, "--dataset-dir", AgentBenchConfig, "dataset_dir", type=Path)
    add_field(
        agent, "--elevation", AgentBenchConfig, "elevation", action=argparse.BooleanOptionalAction
    )
    agent.add_argument("--json", action="store_true", help="print one JSON object")
    agent.set_defaults(func=_bench_agent)
    seg = targets.add_parser("seg", help="learned segmenter inference per frame")
    seg.add_argument(
        "--preset",
        default=param_default(benchmark_segmenter, "preset"),
        choices=SEG_PRESETS,
        help="network preset",
    )
    width, height = (param_default(benchmark_segmenter, k) for k in ("width_px", "height_px"))
    seg.add_argument(
        "--size", type=resolution, default=size_text(width, height), help="frame WIDTHxHEIGHT"
    )
    seg.add_argument(
        "--threads",
        type=positive_int,
        default=param_default(benchmark_segmenter, "num_threads"),
        help="torch CPU threads",
    )
    seg.add_argument("--json", action="store_true", help="print one JSON object")
    seg.set_defaults(func=_bench_seg)
    train = targets.add_parser(
        "train", help="map-level training env against the rendering env: map IoU, frames/s"
    )
    add_field(train, "--preset", TrainBenchConfig, "preset", choices=("paper", "cpu", "debug"))
    add_field(train, "--houses", TrainBenchConfig, "houses", type=positive_int)
    add_field(
        train, "--episodes-per-house", TrainBenchConfig, "episodes_per_house", type=positive_int
    )
    add_field(train, "--decisions", TrainBenchConfig, "decisions", type=positive_int)
    add_field(train, "--workers", TrainBenchConfig, "workers", type=positive_int)
    add_field(train, "--speed-houses", TrainBenchConfig, "speed_houses", type=positive_int)
    add_field(train, "--speed-decisions", TrainBenchConfig, "speed_decisions", type=positive_int)
    add_field(train, "--seed", TrainBenchConfig, "seed", type=int)
    add_field(
        train, "--rebuild-every", TrainBenchConfig, "rebuild_every_steps", type=positive_int,
        help="the map-level env's planner rebuilds its traversable map every N plans",
    )  # fmt: skip
    add_field(
        train, "--rebuild-near", TrainBenchConfig, "rebuild_near_m", type=float, metavar="M",
        help="the map-level env's planner also rebuilds once obstacles within M metres of the "
        "agent changed",
    )  # fmt: skip
    add_field(
        train, "--sr-episodes", TrainBenchConfig, "sr_episodes", type=int, metavar="N",
        help="whole episodes on which the checkpoint's SR is measured in both envs (0: none)",
    )  # fmt: skip
    train.add_argument(
        "--checkpoint",
        help="exported policy of the SR run (default: the committed fse checkpoint of --world, "
        "the simple world's where --world has none)",
    )
    add_field(
        train, "--sweep-frames", TrainBenchConfig, "sweep_frames", type=int, metavar="N",
        help="random poses at which the map-level env's sweep alone is timed (0: not timed)",
    )  # fmt: skip
    add_world_argument(train, "house generator", config_default(TrainBenchConfig, "world"))
    train.add_argument("--json", action="store_true", help="print one JSON object")
    train.set_defaults(func=_bench_train)
    policy = targets.add_parser("policy", help="global policy inference per decision")
    policy.add_argument(
        "--preset", default=NET_PRESETS[0], choices=NET_PRESETS, help="env and network preset"
    )
    policy.add_argument(
        "--method",
        default=config_default(GlobalEnvConfig, "method"),
        help="fse, semexp or fse-no-frontier-map",
    )
    policy.add_argument(
        "--threads",
        type=positive_int,
        default=param_default(benchmark_policy, "threads"),
        help="torch CPU threads",
    )
    policy.add_argument(
        "--candidate-context", action="store_true", help="with the candidate-context head (fse)"
    )
    policy.add_argument("--json", action="store_true", help="print one JSON object")
    policy.set_defaults(func=_bench_policy)
    on_ray = targets.add_parser("ray", help="eval episodes/s: --ray against --workers, alternated")
    on_ray.add_argument(
        "--episodes", type=positive_int, help="val episodes per run (default: RayBenchConfig's)"
    )
    on_ray.add_argument(
        "--repeats", type=positive_int, help="runs of each kind (default: RayBenchConfig's)"
    )
    on_ray.add_argument("--json", action="store_true", help="print one JSON object")
    on_ray.set_defaults(func=_bench_ray)
    ros = targets.add_parser(
        "ros", help="node fsenav over a real roscore: image-to-action latency, sustained rate"
    )
    add_field(ros, "--repeats", RosBenchConfig, "repeats", type=positive_int)
    add_field(ros, "--seg", RosBenchConfig, "seg")
    add_field(ros, "--method", RosBenchConfig, "method")
    ros.add_argument(
        "--size",
        type=resolution,
        default=size_text(*(config_default(RosBenchConfig, k) for k in ("width_px", "height_px"))),
        help="frame WIDTHxHEIGHT",
    )
    ros.add_argument("--json", action="store_true", help="print one JSON object")
    ros.set_defaults(func=_bench_ros)


def _print(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
        return
    width = max(len(k) for k in result)
    for key, value in result.items():
        text = f"{value:.3f}" if isinstance(value, float) else str(value)
        print(f"{key:<{width}}  {text}")


def _bench_sim(args: argparse.Namespace) -> int:
    from fsenav.bench.sim_bench import run_sim_benchmark
    from fsenav.sim.houses import world_config

    world_config(args.world, args.floors)  # a bad world or floors fails before any timing
    config = SimBenchConfig(
        houses=args.houses,
        frames=args.frames,
        env_steps=args.env_steps,
        world=args.world,
        floors=args.floors,
    )
    _print(run_sim_benchmark(config), args.json)
    return 0


def _bench_agent(args: argparse.Namespace) -> int:
    from fsenav.bench.agent_bench import run_agent_benchmark

    config = AgentBenchConfig(
        episodes=args.episodes, dataset_dir=args.dataset_dir, elevation=args.elevation
    )
    if not (config.dataset_dir / "val").is_dir():
        raise FsenavError(f"--dataset-dir {config.dataset_dir}: no val split there")
    _print(run_agent_benchmark(config), args.json)
    return 0


def _bench_train(args: argparse.Namespace) -> int:
    from fsenav.bench.train_bench import run_train_benchmark

    config = TrainBenchConfig(
        preset=args.preset,
        houses=args.houses,
        episodes_per_house=args.episodes_per_house,
        decisions=args.decisions,
        workers=args.workers,
        speed_houses=args.speed_houses,
        speed_decisions=args.speed_decisions,
        seed=args.seed,
        rebuild_every_steps=args.rebuild_every,
        rebuild_near_m=args.rebuild_near,
        world=args.world,
        sr_episodes=args.sr_episodes,
        checkpoint=args.checkpoint,
        sweep_frames=args.sweep_frames,
    )
    _print(run_train_benchmark(config), args.json)
    return 0


def _bench_seg(args: argparse.Namespace) -> int:
    width, height = args.size
    result = benchmark_segmenter(args.preset, width, height, num_threads=args.threads)
    _print(dict(result), args.json)
    return 0


def _bench_policy(args: argparse.Namespace) -> int:
    from fsenav.policy.networks import PolicyNetConfig

    env = GlobalEnvConfig.preset(args.preset, args.method)
    io = env.io
    net = PolicyNetConfig.preset(args.preset)
    if args.candidate_context:
        if env.method != "fse":
            raise FsenavError("--candidate-context needs --method fse")
        net = net.with_candidate_context(env.input_cell_m)
    result = benchmark_policy(net, io.observation_space(), io.action_space(), threads=args.threads)
    _print(dict(result), args.json)
    return 0


def _bench_ray(args: argparse.Namespace) -> int:
    from fsenav.bench.ray_bench import RayBenchConfig, run_ray_benchmark

    given = {"episodes": args.episodes, "repeats": args.repeats}
    config = RayBenchConfig(**{k: v for k, v in given.items() if v is not None})
    _print(run_ray_benchmark(config), args.json)
    return 0


def _bench_ros(args: argparse.Namespace) -> int:
    from fsenav.bench.ros_bench import run_ros_benchmark

    width, height = args.size
    config = RosBenchConfig(
        repeats=args.repeats, seg=args.seg, method=args.method, width_px=width, height_px=height
    )
    _print(run_ros_benchmark(config), args.json)
    return 0
