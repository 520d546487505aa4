"""The RedNet-style network: presets, shapes, fusion, and that it can learn."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import torch
import torch.nn.functional as F  # noqa: N812

from fsenav.core.categories import NUM_CATEGORIES
from fsenav.core.errors import FsenavError
from fsenav.perception.rednet import RedNet, RedNetConfig, count_parameters
from fsenav.perception.seg_dataset import FrameBatch
from fsenav.perception.seg_train import confusion_matrix, iou_from_confusion


def test_cpu_preset_maps_a_processing_frame_to_per_pixel_logits() -> None:
    """The cpu preset turns a 160x120 RGB-D frame into (1, C + 1, 120, 160) finite logits."""
    model = RedNet(RedNetConfig.preset("cpu")).eval()
    with torch.no_grad():
        out = model(torch.rand(1, 3, 120, 160), 5 * torch.rand(1, 1, 120, 160))
    assert out.shape == (1, NUM_CATEGORIES + 1, 120, 160)
    assert out.dtype == torch.float32
    assert torch.isfinite(out).all()
    assert count_parameters(model) < 2_000_000


def test_cpu_large_preset_is_wider_and_deeper_but_stays_small() -> None:
    """cpu-large: 2.4x the cpu preset's parameters (1.88 M, under 4 MB in fp16), the same
    per-pixel logits at 160x120."""
    small = count_parameters(RedNet(RedNetConfig.preset("cpu")))
    model = RedNet(RedNetConfig.preset("cpu-large")).eval()
    large = count_parameters(model)
    assert large == 1_883_561 and 2.3 < large / small < 2.5
    with torch.no_grad():
        out = model(torch.rand(1, 3, 120, 160), 5 * torch.rand(1, 1, 120, 160))
    assert out.shape == (1, NUM_CATEGORIES + 1, 120, 160)
    assert RedNetConfig.from_dict(RedNetConfig.preset("cpu-large").to_dict()).name == "cpu-large"


def test_paper_preset_has_resnet50_sized_encoders_and_runs() -> None:
    """The paper preset (two bottleneck 3-4-6-3 encoders) builds and runs on a small input."""
    config = RedNetConfig.preset("paper")
    assert config.stage_blocks == (3, 4, 6, 3)
    assert config.stage_channels == (256, 512, 1024, 2048)
    model = RedNet(config).eval()
    assert count_parameters(model.rgb_encoder) > 20_000_000
    with torch.no_grad():
        out = model(torch.rand(1, 3, 48, 64), torch.rand(1, 1, 48, 64))
    assert out.shape == (1, NUM_CATEGORIES + 1, 48, 64)


def test_depth_changes_the_output(tiny_config: RedNetConfig) -> None:
    """Depth is fused into the RGB stream: same RGB, different depth, different logits."""
    torch.manual_seed(0)
    model = RedNet(tiny_config).eval()
    rgb = torch.rand(1, 3, 48, 64)
    with torch.no_grad():
        near = model(rgb, torch.full((1, 1, 48, 64), 1.0))
        far = model(rgb, torch.full((1, 1, 48, 64), 4.0))
    assert not torch.allclose(near, far)


def test_config_round_trips_through_a_dict() -> None:
    """to_dict/from_dict restore the same frozen config; unknown presets are a user error."""
    config = RedNetConfig.preset("paper")
    assert RedNetConfig.from_dict(config.to_dict()) == config
    with pytest.raises(FsenavError, match="unknown segmenter preset"):
        RedNetConfig.preset("huge")


def test_tiny_model_overfits_a_handful_of_frames(
    synthetic_frames: Callable[..., FrameBatch], tiny_config: RedNetConfig
) -> None:
    """On 8 synthetic frames, 60 AdamW steps cut the loss by > 50 % and lift shape mIoU."""
    torch.manual_seed(0)
    frames = synthetic_frames(8)
    rgb = torch.from_numpy(frames.rgb).permute(0, 3, 1, 2).float() / 255.0
    depth = torch.from_numpy(frames.depth_m())[:, None]
    label = torch.from_numpy(frames.label).long()
    model = RedNet(tiny_config)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-2)

    def miou() -> float:
        model.eval()
        with torch.no_grad():
            pred = model(rgb, depth).argmax(1).numpy()
        model.train()
        per = iou_from_confusion(confusion_matrix(pred, frames.label)).per_category_iou
        return float(np.mean([v for v in per.values() if v is not None]))

    iou_before = miou()
    losses = []
    for _ in range(60):
        loss = F.cross_entropy(model(rgb, depth), label)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    iou_after = miou()
    assert np.mean(losses[-5:]) < 0.5 * losses[0]
    assert iou_after > iou_before + 0.3
    assert set(np.unique(frames.label).tolist()) == {0, 1, 5}
