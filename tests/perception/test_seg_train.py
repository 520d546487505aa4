"""Training, evaluation metrics, augmentation and the ``fsenav seg`` commands."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from fsenav.core.categories import GOAL_CATEGORIES, NUM_CATEGORIES
from fsenav.core.errors import FsenavError
from fsenav.perception.seg_dataset import AugmentConfig, FrameBatch, augment_batch
from fsenav.perception.seg_train import (
    SegTrainConfig,
    _FrameCounts,
    class_weights,
    confusion_matrix,
    evaluate,
    false_positive_categories,
    iou_from_confusion,
    missed_categories,
    predict_labels,
    train,
)
from fsenav.perception.segmenter import CHECKPOINTS, GroundTruthSegmenter, LearnedSegmenter

K = NUM_CATEGORIES + 1


def test_iou_from_a_hand_made_confusion_matrix() -> None:
    """chair: 2 right, 1 missed, 1 false alarm -> IoU 2/4; toilet perfect -> 1; absent -> None."""
    label = np.array([0, 0, 1, 1, 1, 5, 5])
    pred = np.array([0, 1, 1, 1, 0, 5, 5])
    result = iou_from_confusion(confusion_matrix(pred, label))
    assert result.per_category_iou["chair"] == pytest.approx(0.5)
    assert result.per_category_iou["toilet"] == pytest.approx(1.0)
    assert result.per_category_iou["bed"] is None
    assert result.miou == pytest.approx(0.75)
    assert result.miou_goal == pytest.approx(0.75)
    assert result.pixel_accuracy == pytest.approx(5 / 7)


def test_goal_confusion_rows_are_shares_of_each_true_class() -> None:
    """Couch pixels (id 2): 3 right, 1 called chair (1); background: 1 called chair, 1 sink
    (a non-goal: 'other'), 2 right; chair pixels absent from the truth: no chair row."""
    label = np.array([2, 2, 2, 2, 0, 0, 0, 0])
    pred = np.array([2, 2, 2, 1, 1, 8, 0, 0])
    rows = iou_from_confusion(confusion_matrix(pred, label)).goal_confusion()
    assert set(rows) == {"couch", "background"}
    assert rows["couch"]["couch"] == pytest.approx(0.75)
    assert rows["couch"]["chair"] == pytest.approx(0.25)
    assert rows["background"] == pytest.approx(
        {"chair": 0.25, "couch": 0.0, "potted_plant": 0.0, "bed": 0.0, "toilet": 0.0,
         "tv": 0.0, "background": 0.5, "other": 0.25}
    )  # fmt: skip
    assert all(sum(r.values()) == pytest.approx(1.0) for r in rows.values())


def test_goal_miou_ignores_non_goal_categories() -> None:
    """A perfect sink (not a goal) raises miou but leaves miou_goal at the chair's IoU."""
    label = np.array([1, 1, 8, 8])
    pred = np.array([1, 0, 8, 8])
    result = iou_from_confusion(confusion_matrix(pred, label))
    assert result.miou_goal == pytest.approx(0.5)
    assert result.miou == pytest.approx(0.75)
    assert "sink" not in GOAL_CATEGORIES


def test_all_zero_scores_predict_background() -> None:
    """Pixels whose every category score is 0 (thresholded away) count as background."""
    scores = np.zeros((NUM_CATEGORIES, 2, 2), np.float32)
    scores[3, 0, 0] = 0.7
    np.testing.assert_array_equal(predict_labels(scores), [[4, 0], [0, 0]])


def test_ground_truth_segmenter_scores_perfect_iou(
    synthetic_frames: Callable[..., FrameBatch],
) -> None:
    """Evaluating the ground-truth segmenter gives IoU 1 on every category present."""
    result = evaluate(GroundTruthSegmenter(), [synthetic_frames(3)])
    assert result.miou == 1.0 and result.miou_goal == 1.0 and result.frames == 3
    present = {k for k, v in result.per_category_iou.items() if v is not None}
    assert present == {"chair", "toilet"}


def test_rare_classes_get_larger_weights() -> None:
    """ENet weighting: a class with fewer pixels weighs more; 'none' weighs all equally."""
    labels = np.array([0] * 90 + [1] * 9 + [2] * 1, np.uint8)
    w = class_weights(labels, "enet")
    assert w.shape == (K,) and w[2] > w[1] > w[0]
    assert torch.equal(class_weights(labels, "none"), torch.ones(K))


def test_augmentation_keeps_shapes_and_only_known_labels(
    synthetic_frames: Callable[..., FrameBatch],
) -> None:
    """Augmented batches keep shapes, dtypes and value ranges; labels stay a subset."""
    frames = synthetic_frames(4)
    rgb = torch.from_numpy(frames.rgb).permute(0, 3, 1, 2).float() / 255
    depth = torch.from_numpy(frames.depth_m())[:, None]
    label = torch.from_numpy(frames.label).long()
    gen = torch.Generator().manual_seed(0)
    config = replace(AugmentConfig(), crop_prob=1.0)
    a_rgb, a_depth, a_label = augment_batch(rgb, depth, label, config, gen)
    assert a_rgb.shape == rgb.shape and a_depth.shape == depth.shape
    assert a_label.shape == label.shape and a_label.dtype == torch.long
    assert a_rgb.min() >= 0.0 and a_rgb.max() <= 1.0
    assert set(a_label.unique().tolist()) <= {0, 1, 5}
    assert not torch.equal(a_rgb, rgb)


def test_flip_alone_mirrors_all_three_images(synthetic_frames: Callable[..., FrameBatch]) -> None:
    """With only flips on (probability 1), rgb, depth and labels are mirrored exactly."""
    frames = synthetic_frames(2)
    rgb = torch.from_numpy(frames.rgb).permute(0, 3, 1, 2).float() / 255
    depth = torch.from_numpy(frames.depth_m())[:, None]
    label = torch.from_numpy(frames.label).long()
    config = replace(AugmentConfig.none(), flip_prob=1.0)
    out = augment_batch(rgb, depth, label, config, torch.Generator().manual_seed(0))
    for before, after in zip((rgb, depth, label), out, strict=True):
        assert torch.equal(after, before.flip(-1))


def _debug_config() -> SegTrainConfig:
    return replace(
        SegTrainConfig.preset_config("debug"),
        batch_size=4,
        epochs=2,
        num_threads=1,
        checkpoint_every_steps=2,
        log_every_steps=1,
    )


def test_training_writes_a_loadable_checkpoint_and_resumes(
    synthetic_dataset: Path, tmp_path: Path
) -> None:
    """A tiny run writes model.pt/model.json/train_state.pt/tb; --resume continues the count."""
    out = tmp_path / "run"
    first = train(synthetic_dataset, out, _debug_config(), progress=False)
    assert first.steps == 6  # 12 frames / batch 4 = 3 steps per epoch, 2 epochs
    assert np.isfinite(first.first_loss) and np.isfinite(first.last_loss)
    for name in ("model.pt", "model.json", "train_state.pt"):
        assert (out / name).is_file()
    assert any((out / "tb").iterdir())
    resolved = json.loads((out / "model.json").read_text())
    assert resolved["train"]["batch_size"] == 4 and resolved["model"]["name"] == "cpu"
    LearnedSegmenter(out / "model.pt")  # loads
    with pytest.raises(FsenavError, match="--resume"):
        train(synthetic_dataset, out, _debug_config(), progress=False)
    more = train(synthetic_dataset, out, replace(_debug_config(), epochs=3), resume=True,
                 progress=False)  # fmt: skip
    assert more.steps == 9


def test_fine_tuning_starts_from_the_given_weights(synthetic_dataset: Path, tmp_path: Path) -> None:
    """--init: a run starting from a checkpoint begins at that checkpoint's loss (not a fresh
    network's), and a checkpoint of another network preset is refused, naming both."""
    base = train(synthetic_dataset, tmp_path / "base", replace(_debug_config(), epochs=4),
                 progress=False)  # fmt: skip
    tuned = train(
        synthetic_dataset, tmp_path / "tuned",
        replace(_debug_config(), epochs=1, init_checkpoint=str(base.checkpoint_path)),
        progress=False,
    )  # fmt: skip
    assert tuned.first_loss < base.first_loss
    wrong = replace(_debug_config(), preset="cpu-large", init_checkpoint=str(base.checkpoint_path))
    with pytest.raises(FsenavError, match="not the 'cpu-large' preset's; pass --preset cpu"):
        train(synthetic_dataset, tmp_path / "wrong", wrong, progress=False)


def _cli(argv: Sequence[str]) -> int:
    """Run ``fsenav ...`` through the real CLI if ``seg`` is registered there, else locally."""
    from fsenav.cli import seg

    try:
        from fsenav.cli import _subcommands, main

        if seg.register in _subcommands():
            return main(list(argv))
    except ImportError:  # the CLI table names modules that have not landed yet
        pass
    parser = argparse.ArgumentParser(prog="fsenav")
    seg.register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(list(argv))
    return int(args.func(args))


def test_cli_train_then_eval_prints_json_last(
    synthetic_dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`fsenav seg train` with a tiny budget, then `seg eval --json`: JSON with the mIoUs last."""
    out = tmp_path / "run"
    code = _cli(["seg", "train", "--dataset-dir", str(synthetic_dataset), "--out", str(out),
                 "--preset", "debug", "--epochs", "1", "--batch-size", "6", "--threads", "1",
                 "--no-progress"])  # fmt: skip
    assert code == 0 and (out / "model.pt").is_file()
    capsys.readouterr()
    code = _cli(["seg", "eval", "--split", str(synthetic_dataset), "--checkpoint",
                 str(out / "model.pt"), "--json", "--no-progress"])  # fmt: skip
    assert code == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    report = json.loads(last)
    assert {"miou", "miou_goal", "per_category_iou", "false_positive_rate"} <= set(report)
    assert set(report["per_category_iou"]) >= set(GOAL_CATEGORIES)
    assert report["frames"] == 12


def test_cli_eval_defaults_to_the_checkpoint_of_the_world_it_renders(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Without --checkpoint, `seg eval` of one world's houses runs that world's committed
    network (homes: its own; zoned: the simple world's), and says which in its JSON."""
    for world, trained_in in (("homes", "homes"), ("zoned", "simple")):
        code = _cli(["seg", "eval", "--split", "val", "--worlds", world, "--houses", "1",
                     "--frames-per-house", "2", "--json", "--no-progress"])  # fmt: skip
        assert code == 0
        report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert report["segmenter"] == str(CHECKPOINTS[trained_in]), world
        assert report["frames"] == 2


def test_cli_eval_of_an_unknown_split_is_a_user_error(tmp_path: Path) -> None:
    """`seg eval --split <neither a split nor a folder>` fails as a user error (exit code 2)."""
    argv = ["seg", "eval", "--split", str(tmp_path / "absent"), "--checkpoint", "gt", "--json"]
    try:
        code = _cli(argv)
    except FsenavError as err:  # the local parser does not turn errors into exit codes
        code = err.exit_code
    assert code == 2


def test_false_positive_frames_count_blobs_away_from_any_true_object() -> None:
    """A 100x100 frame (min blob 20 px): a 20-pixel chair blob on the floor makes it a chair
    false positive, 19 pixels do not; a chair prediction spilling 100 pixels over a true
    chair's edge is not one, nor two 10-pixel blobs apart."""
    label = np.zeros((100, 100), np.uint8)
    label[:50, :50] = 1  # a true chair
    pred = label.copy()
    pred[50:52, :50] = 1  # spills over the chair's edge: touches the true chair
    assert false_positive_categories(pred, label) == []
    pred[90, 0:19] = 1  # 19 chair pixels away from it
    assert false_positive_categories(pred, label) == []
    pred[80, 0:10] = 1  # 10 more, but another blob
    assert false_positive_categories(pred, label) == []
    pred[91, 0] = 1  # the first blob's 20th pixel
    assert false_positive_categories(pred, label) == ["chair"]
    pred[60:65, 60:64] = 5  # 20 toilet pixels where there is no toilet
    assert false_positive_categories(pred, label) == ["chair", "toilet"]


def test_evaluate_reports_false_positive_rates_per_goal_category(
    synthetic_frames: Callable[..., FrameBatch],
) -> None:
    """The ground-truth segmenter has no false-positive frame; the JSON carries every goal."""
    result = evaluate(GroundTruthSegmenter(), [synthetic_frames(4)])
    report = result.to_json_dict()
    assert report["false_positive_frames"] == dict.fromkeys(GOAL_CATEGORIES, 0)
    assert report["false_positive_rate"] == dict.fromkeys(GOAL_CATEGORIES, 0.0)
    counted = iou_from_confusion(np.zeros((K, K), np.int64), 4, {"tv": 1})
    assert counted.false_positive_rate()["tv"] == pytest.approx(0.25)
    assert counted.false_positive_rate()["bed"] == 0.0


def test_a_goal_is_missed_when_too_few_of_its_pixels_are_predicted() -> None:
    """A 100x100 frame (min 20 px): a true chair of 50 px is visible; 19 of its pixels called
    chair miss it, 20 find it; a 19-pixel toilet is not visible at all."""
    label = np.zeros((100, 100), np.uint8)
    label[0, :50] = 1  # a true chair, 50 px
    label[10, :19] = 5  # a 19-pixel toilet
    pred = np.zeros_like(label)
    pred[0, :19] = 1
    assert missed_categories(pred, label) == (["chair"], ["chair"])
    pred[0, 19] = 1
    assert missed_categories(pred, label) == (["chair"], [])


def test_perception_noise_rates_from_the_frame_counts(
    synthetic_frames: Callable[..., FrameBatch],
) -> None:
    """Hand-made frames: a chair visible in 2 frames and missed in 1, a false-positive tv in 1
    of the 3: goal miss rate 0.5, false-positive rate 1/3; the ground-truth segmenter on
    synthetic frames misses nothing and makes no false positive."""
    label = np.zeros((3, 100, 100), np.uint8)
    label[:2, :50, :50] = 1  # a chair in frames 0 and 1
    pred = label.copy()
    pred[1] = 0  # frame 1 misses it
    pred[2, 60:65, 60:64] = 6  # frame 2: 20 tv pixels where there is no tv
    counts = _FrameCounts()
    for k in range(3):
        counts.add(pred[k], label[k])
    result = counts.result(np.zeros((K, K), np.int64))
    assert result.perception_noise() == pytest.approx(
        {"goal_miss_rate": 0.5, "false_positive_rate": 1 / 3}
    )
    assert result.to_json_dict()["missed_frames"]["chair"] == 1
    perfect = evaluate(GroundTruthSegmenter(), [synthetic_frames(4)])
    assert sum(perfect.visible_frames.values()) > 0
    assert perfect.perception_noise() == {"goal_miss_rate": 0.0, "false_positive_rate": 0.0}
