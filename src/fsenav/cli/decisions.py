"""``fsenav decisions``: score goal choosers on collected oracle decisions.

Cloning reports its held-out figures on a random tenth of the decisions it was given, whose
episodes it has also fitted; this command scores any exported policies, the top-1 rule and a
random choice on a chosen range of shards (e.g. shards a policy never saw), so such figures
come from a command. SemExp's decisions (its goal grid, unranked) get no top-1 row.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fsenav.cli.commands import command_help
from fsenav.cli.common import SubParsers, param_default
from fsenav.core.errors import FsenavError
from fsenav.rl.imitation import load_shards


def register(sub: SubParsers) -> None:
    parser = sub.add_parser(
        "decisions",
        help=command_help("decisions"),
        description="Matches with the oracle and regret (metres beyond the best valid "
        "candidate's goal distance) on the shards FIRST..LAST of OUT/imitation.",
    )
    parser.add_argument("--shards", type=Path, required=True, help="a run's imitation folder")
    parser.add_argument(
        "--first-shard",
        type=int,
        default=param_default(load_shards, "first"),
        help="first shard (by order)",
    )
    parser.add_argument("--last-shard", type=int, help="last shard, inclusive (default: all)")
    parser.add_argument(
        "--checkpoint", type=Path, nargs="*", default=[], help="exported policies to score"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_score)


def _score(args: argparse.Namespace) -> int:
    import numpy as np

    from fsenav.policy.checkpoint import load_policy
    from fsenav.policy.policy_io import METHODS, PolicyIOConfig
    from fsenav.rl.imitation import (
        finite_mean,
        policy_choices,
        random_choice_regret,
        score_choices,
        top1_choices,
    )

    if args.first_shard < 0 or (args.last_shard is not None and args.last_shard < args.first_shard):
        raise FsenavError(f"bad shard range {args.first_shard}..{args.last_shard}")
    data = load_shards(args.shards, args.first_shard, args.last_shard)
    index = np.arange(len(data))
    rows: dict[str, tuple[float, float]] = {}
    if data.mask.shape[1] == PolicyIOConfig.num_frontiers:  # ranked frontiers, not a goal grid
        rows["top1"] = score_choices(data, index, top1_choices(data.mask))
    chance = float(np.mean(1.0 / data.mask.sum(1)))  # the label is always valid
    rows["random"] = (chance, finite_mean(random_choice_regret(data.distances, data.mask)))
    for path in args.checkpoint:
        loaded = load_policy(path, METHODS)
        if loaded.io.num_actions != data.mask.shape[1]:
            raise FsenavError(
                f"{path}: a {loaded.io.method} policy of {loaded.io.num_actions} actions; the "
                f"decisions in {args.shards} have {data.mask.shape[1]}"
            )
        rows[str(path)] = score_choices(data, index, policy_choices(loaded.policy, data, index))
    result = {
        "decisions": len(data),
        "shards": [args.first_shard, args.last_shard],
        "choosers": {k: {"accuracy": a, "regret_m": r} for k, (a, r) in rows.items()},
    }
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{len(data)} decisions, shards {args.first_shard}..{args.last_shard or 'last'}")
    print("| chooser | matches the oracle | regret (m) |\n|---|---|---|")
    for name, (accuracy, regret) in rows.items():
        print(f"| {name} | {accuracy:.3f} | {regret:.2f} |")
    return 0
