"""``fsenav seg``: render segmentation data, train the RGB-D segmenter, evaluate it.

Examples::

    fsenav seg dataset --split train --houses 40 --frames-per-house 150 --out data/seg/train
    fsenav seg train --dataset-dir data/seg/train --out runs/seg --preset cpu --minutes 90
    fsenav seg train --dataset-dir data/seg/train --out runs/seg --resume
    fsenav seg eval --split val --checkpoint runs/seg/model.pt --json
    fsenav seg eval --split data/seg/val --checkpoint runs/seg/model.pt --json
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from fsenav.cli.commands import command_help
from fsenav.cli.common import (
    RawDescriptionHelpFormatter,
    SubParsers,
    add_field,
    config_default,
    config_doc,
    param_default,
    resolution,
    size_text,
)
from fsenav.core.errors import FsenavError
from fsenav.perception.seg_dataset import SegDatasetConfig
from fsenav.perception.seg_train import SegTrainConfig
from fsenav.perception.segmenter import load_segmenter

TRAIN_PRESETS = ("cpu", "cpu-large", "paper", "debug")


def register(subparsers: SubParsers) -> None:
    """Add ``seg`` with its ``dataset``, ``train`` and ``eval`` subcommands."""
    parser = subparsers.add_parser(
        "seg", help=command_help("seg"), description=__doc__,
        formatter_class=RawDescriptionHelpFormatter,
    )  # fmt: skip
    sub = parser.add_subparsers(dest="seg_command", required=True, metavar="SUBCOMMAND")
    _add_dataset(sub)
    _add_train(sub)
    _add_eval(sub)


def _add_render_args(p: argparse.ArgumentParser, houses: int, frames: int) -> None:
    """The frames to render (:class:`~fsenav.perception.seg_dataset.SegDatasetConfig`)."""
    p.add_argument("--houses", type=int, default=houses, help="houses of the split to render")
    p.add_argument("--frames-per-house", type=int, default=frames, help="frames per house")
    width, height = (config_default(SegDatasetConfig, k) for k in ("width_px", "height_px"))
    p.add_argument(
        "--size", type=resolution, default=size_text(width, height), help="frame size WxH"
    )
    add_field(p, "--seed", SegDatasetConfig, "seed", type=int, help="seed of the camera poses")
    add_field(p, "--close-fraction", SegDatasetConfig, "close_fraction", type=float)
    p.add_argument(
        "--worlds",
        type=_world_list,
        default=",".join(config_default(SegDatasetConfig, "worlds")),
        help="house generators taken in turn, comma-separated (e.g. simple,zoned,homes)",
    )


def _world_list(text: str) -> tuple[str, ...]:
    """``simple,zoned`` -> ``("simple", "zoned")``; the config checks the names."""
    return tuple(w.strip() for w in text.split(",") if w.strip())


def _add_dataset(sub: Any) -> None:
    p = sub.add_parser("dataset", help="render labelled frames of a split's houses to .npz shards")
    add_field(p, "--split", SegDatasetConfig, "split", help="house split")
    p.add_argument("--out", required=True, type=Path, help="dataset folder (resumable)")
    _add_render_args(
        p,
        houses=config_default(SegDatasetConfig, "num_houses"),
        frames=config_default(SegDatasetConfig, "frames_per_house"),
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run_dataset)


def _preset_help(name: str, about: str | None = None) -> str:
    """Help of a training option that overrides the preset: its value in each preset."""
    values = ", ".join(
        f"{preset} {getattr(SegTrainConfig.preset_config(preset), name)}"
        for preset in TRAIN_PRESETS
    )
    return f"{about or config_doc(SegTrainConfig, name)} (default: the preset's: {values})"


def _add_train(sub: Any) -> None:
    p = sub.add_parser("train", help="train the RGB-D segmenter on a dataset folder")
    p.add_argument(
        "--dataset-dir", required=True, type=Path, help="dataset folder (fsenav seg dataset)"
    )
    p.add_argument("--out", required=True, type=Path, help="run folder: model.pt, logs, state")
    add_field(p, "--preset", SegTrainConfig, "preset", choices=TRAIN_PRESETS,
              help="training preset (network and defaults)")  # fmt: skip
    p.add_argument("--epochs", type=int, help=_preset_help("epochs"))
    p.add_argument(
        "--minutes",
        type=float,
        help=_preset_help("max_minutes", "wall-clock budget of this call (0: none)"),
    )
    p.add_argument("--batch-size", type=int, help=_preset_help("batch_size"))
    p.add_argument("--lr", type=float, help=_preset_help("learning_rate"))
    p.add_argument("--checkpoint-every", type=int, help=_preset_help("checkpoint_every_steps"))
    p.add_argument("--device", help=_preset_help("device"))
    p.add_argument("--threads", type=int, help=_preset_help("num_threads"))
    p.add_argument("--seed", type=int, help=_preset_help("seed"))
    p.add_argument("--no-augment", action="store_true", help="train without augmentation")
    p.add_argument(
        "--init", default=None, metavar="PT",
        help="start from this checkpoint's weights (fine-tuning; same network preset)",
    )  # fmt: skip
    p.add_argument("--resume", action="store_true", help="continue the run in --out")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run_train)


def _add_eval(sub: Any) -> None:
    p = sub.add_parser("eval", help="IoU of a segmenter on a split's houses or a dataset folder")
    p.add_argument("--split", default="val",
                   help="split name (its houses rendered on the fly; a name wins over a "
                        "folder of that name) or a dataset folder")  # fmt: skip
    p.add_argument("--checkpoint", default=None,
                   help="checkpoint .pt, or a segmenter spec (gt, module:callable) "
                        "(default: the committed checkpoint of the one --worlds "
                        "named, else the default world's)")  # fmt: skip
    _add_render_args(p, houses=10, frames=50)
    p.add_argument(
        "--threshold",
        type=float,
        default=param_default(load_segmenter, "confidence_threshold"),
        help="confidence threshold",
    )
    p.add_argument("--device", default=param_default(load_segmenter, "device"), help="torch device")
    p.add_argument("--json", action="store_true", help="print the result as JSON (last line)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run_eval)


def _dataset_config(args: argparse.Namespace) -> SegDatasetConfig:
    """The frames ``seg dataset`` and ``seg eval`` render, from their shared options."""
    w, h = args.size
    return SegDatasetConfig(
        split=args.split,
        num_houses=args.houses,
        frames_per_house=args.frames_per_house,
        width_px=w,
        height_px=h,
        seed=args.seed,
        close_fraction=args.close_fraction,
        worlds=_world_list(args.worlds) if isinstance(args.worlds, str) else args.worlds,
    )


def run_dataset(args: argparse.Namespace) -> int:
    """``fsenav seg dataset``."""
    from fsenav.perception.seg_dataset import write_dataset

    config = _dataset_config(args)
    out = write_dataset(config, args.out, progress=not args.no_progress)
    print(f"wrote {config.num_houses * config.frames_per_house} frames to {out}")
    return 0


def _train_config(args: argparse.Namespace) -> Any:
    from fsenav.perception.seg_dataset import AugmentConfig

    config = SegTrainConfig.preset_config(args.preset)
    overrides = {
        "epochs": args.epochs,
        "max_minutes": args.minutes,
        "batch_size": args.batch_size,
        "learning_rate": args.lr,
        "checkpoint_every_steps": args.checkpoint_every,
        "device": args.device,
        "num_threads": args.threads,
        "seed": args.seed,
        "init_checkpoint": args.init,
    }
    config = replace(config, **{k: v for k, v in overrides.items() if v is not None})
    if args.no_augment:
        config = replace(config, augment=AugmentConfig.none())
    return config


def run_train(args: argparse.Namespace) -> int:
    """``fsenav seg train``."""
    from fsenav.perception.seg_train import train

    summary = train(
        args.dataset_dir, args.out, _train_config(args), resume=args.resume,
        progress=not args.no_progress,
    )  # fmt: skip
    print(
        f"trained {summary.steps} steps ({summary.epochs_done} epochs, {summary.minutes:.1f} min): "
        f"loss {summary.first_loss:.4f} -> {summary.last_loss:.4f}; "
        f"checkpoint {summary.checkpoint_path}"
    )
    return 0


def _eval_frames(args: argparse.Namespace) -> Any:
    from fsenav.perception.seg_dataset import (
        iter_split_frames,
        load_dataset,
    )
    from fsenav.sim.episodes import SPLIT_SEED_BASES

    if args.split not in SPLIT_SEED_BASES:
        if not Path(args.split).is_dir():
            known = ", ".join(SPLIT_SEED_BASES)
            raise FsenavError(f"--split {args.split!r} is neither a split ({known}) nor a folder")
        return [load_dataset(args.split)[1]]
    config = _dataset_config(args)
    return iter_split_frames(config)


def _print_goal_confusion(rows: dict[str, dict[str, float]]) -> None:
    """The goal categories' confusion, a row per true class, shares of its pixels."""
    if not rows:
        return
    cols = list(next(iter(rows.values())))
    print("goal confusion (row: true class; columns: predicted share of its pixels)")
    print(f"{'':>14}" + "".join(f"{c[:10]:>11}" for c in cols))
    for name, row in rows.items():
        print(f"{name:>14}" + "".join(f"{row[c]:>11.3f}" for c in cols))


def run_eval(args: argparse.Namespace) -> int:
    """``fsenav seg eval``; with ``--json`` the last line is the JSON result."""
    from fsenav.perception.seg_train import evaluate
    from fsenav.perception.segmenter import default_checkpoint

    worlds = tuple(args.worlds)
    spec = args.checkpoint or str(default_checkpoint(worlds[0] if len(worlds) == 1 else None))
    segmenter = load_segmenter(spec, confidence_threshold=args.threshold, device=args.device)
    result = evaluate(segmenter, _eval_frames(args), progress=not args.no_progress)
    report = result.to_json_dict()
    report.update({"split": str(args.split), "segmenter": spec})
    if not args.json:
        rates = report["false_positive_rate"]
        print(f"{'category':>14}  IoU    false-positive frames")
        for name, iou in report["per_category_iou"].items():
            rate = rates.get(name)
            fp = "" if rate is None else f"  {rate:.3f}"
            print(f"{name:>14}  {'-' if iou is None else f'{iou:.3f}'}{fp}")
        print(f"mIoU {report['miou']}  goal mIoU {report['miou_goal']}  ({result.frames} frames)")
        _print_goal_confusion(report["goal_confusion"])
    else:
        print(json.dumps(report))
    return 0
