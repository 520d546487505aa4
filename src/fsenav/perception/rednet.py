"""A RedNet-style RGB-D segmentation network in plain PyTorch.

The paper segments frames with RedNet (Jiang et al. 2018): two residual encoders, one for RGB
and one for depth, whose features are fused stage by stage (the depth stage output is added
into the RGB stream before the next RGB stage), and a decoder that upsamples the fused features
back to the input resolution with skip connections from every fused encoder stage. This module
implements that structure from the description; it shares no code with RedNet's release.

Shapes: the network takes ``rgb`` (B, 3, H, W) float in [0, 1] and ``depth_m`` (B, 1, H, W)
float metres, and returns logits (B, K, H, W) over ``K = num_classes`` classes, class 0 being
background and class ``c`` the 1-based category id ``c``. Any ``H, W`` works; the decoder
resizes to the skip features' sizes, so 160x120 (not divisible by 32) is fine.

Presets (:meth:`RedNetConfig.preset`):

* ``cpu``: basic residual blocks with widths 16-32-64-128, one block per stage; meant for
  160x120 input on a 2-core CPU (see :func:`fsenav.bench.seg_bench.benchmark_segmenter`).
* ``cpu-large``: the same blocks, wider (24-48-96-160) and two per stage but the last: about
  2.4x the ``cpu`` preset's parameters (1.9 M, 3.8 MB in fp16), for 160x120 input where a
  stronger network must still keep the agent's rate on a CPU.
* ``paper``: ResNet-50-sized bottleneck encoders (3-4-6-3 blocks, outputs 256-512-1024-2048)
  for each modality, as RedNet uses; meant for a GPU.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

import torch
import torch.nn.functional as F  # noqa: N812
from torch import nn

from fsenav.core.categories import NUM_CATEGORIES
from fsenav.core.errors import FsenavError

BlockKind = Literal["basic", "bottleneck"]


@dataclass(frozen=True)
class RedNetConfig:
    """Architecture of :class:`RedNet`; saved inside every checkpoint."""

    name: str = "cpu"
    """Name of the preset these values came from (informational)."""
    block: BlockKind = "basic"
    """Residual block of the encoders: ``basic`` (two 3x3 convs) or ``bottleneck`` (1-3-1)."""
    stem_channels: int = 16
    """Channels of the stride-2 stem convolution of each encoder."""
    stage_channels: tuple[int, ...] = (16, 32, 64, 128)
    """Output channels of the encoder stages (strides 4, 8, 16, 32 relative to the input)."""
    stage_blocks: tuple[int, ...] = (1, 1, 1, 1)
    """Residual blocks per encoder stage."""
    decoder_channels: tuple[int, ...] = (64, 32, 16, 16)
    """Channels of the decoder after each upsampling step (strides 16, 8, 4, 2)."""
    num_classes: int = NUM_CATEGORIES + 1
    """Output classes: background plus one per category."""
    max_depth_m: float = 5.0
    """Depth (metres) mapped to 1.0 by the network's input normalisation; larger is clipped."""

    def __post_init__(self) -> None:
        if len(self.stage_channels) != 4 or len(self.stage_blocks) != 4:
            raise FsenavError("RedNetConfig needs exactly 4 encoder stages")
        if len(self.decoder_channels) != 4:
            raise FsenavError("RedNetConfig needs exactly 4 decoder widths")
        if self.num_classes < 2:
            raise FsenavError(f"num_classes must be >= 2, got {self.num_classes}")

    @staticmethod
    def preset_names() -> tuple[str, ...]:
        return tuple(_PRESETS)

    @classmethod
    def preset(cls, name: str, num_classes: int = NUM_CATEGORIES + 1) -> RedNetConfig:
        """The named preset (:data:`_PRESETS`) for ``num_classes`` output classes."""
        if name not in _PRESETS:
            known = ", ".join(_PRESETS)
            raise FsenavError(f"unknown segmenter preset {name!r}; known: {known}")
        return cls(name=name, num_classes=num_classes, **_PRESETS[name])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (tuples become lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RedNetConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise FsenavError(f"unknown RedNetConfig fields: {sorted(unknown)}")
        values: dict[str, Any] = {
            k: tuple(v) if isinstance(v, list) else v for k, v in data.items()
        }
        return cls(**values)


def _conv_bn_relu(c_in: int, c_out: int, kernel: int = 3, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, kernel, stride=stride, padding=kernel // 2, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    )


_PRESETS: dict[str, dict[str, Any]] = {
    "cpu": {},
    "cpu-large": {
        "stem_channels": 24,
        "stage_channels": (24, 48, 96, 160),
        "stage_blocks": (2, 2, 2, 1),
        "decoder_channels": (96, 48, 24, 24),
    },
    "paper": {
        "block": "bottleneck",
        "stem_channels": 64,
        "stage_channels": (256, 512, 1024, 2048),
        "stage_blocks": (3, 4, 6, 3),
        "decoder_channels": (512, 256, 128, 64),
    },
}
"""Each preset's fields that differ from :class:`RedNetConfig`'s defaults (the module
docstring says what each is for)."""


class _BasicBlock(nn.Module):
    """Two 3x3 convolutions with an identity (or 1x1 projection) shortcut."""

    def __init__(self, c_in: int, c_out: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(c_out)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(c_out)
        self.shortcut = _shortcut(c_in, c_out, stride)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)), inplace=True)
        y = self.bn2(self.conv2(y))
        return F.relu(y + self.shortcut(x), inplace=True)


class _Bottleneck(nn.Module):
    """1x1 reduce, 3x3 (strided), 1x1 expand to ``c_out`` (= 4x the inner width)."""

    def __init__(self, c_in: int, c_out: int, stride: int) -> None:
        super().__init__()
        inner = c_out // 4
        self.conv1 = nn.Conv2d(c_in, inner, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(inner)
        self.conv2 = nn.Conv2d(inner, inner, 3, stride=stride, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(inner)
        self.conv3 = nn.Conv2d(inner, c_out, 1, bias=False)
        self.bn3 = nn.BatchNorm2d(c_out)
        self.shortcut = _shortcut(c_in, c_out, stride)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)), inplace=True)
        y = F.relu(self.bn2(self.conv2(y)), inplace=True)
        y = self.bn3(self.conv3(y))
        return F.relu(y + self.shortcut(x), inplace=True)


def _shortcut(c_in: int, c_out: int, stride: int) -> nn.Module:
    if c_in == c_out and stride == 1:
        return nn.Identity()
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 1, stride=stride, bias=False), nn.BatchNorm2d(c_out)
    )


def _stage(block: BlockKind, c_in: int, c_out: int, n_blocks: int, stride: int) -> nn.Sequential:
    cls = _BasicBlock if block == "basic" else _Bottleneck
    layers: list[nn.Module] = [cls(c_in, c_out, stride)]
    layers += [cls(c_out, c_out, 1) for _ in range(n_blocks - 1)]
    return nn.Sequential(*layers)


class _Encoder(nn.Module):
    """Stem (7x7 stride 2 + 3x3 max-pool) and four residual stages (strides 4, 8, 16, 32)."""

    def __init__(self, config: RedNetConfig, in_channels: int) -> None:
        super().__init__()
        self.stem = _conv_bn_relu(in_channels, config.stem_channels, kernel=7, stride=2)
        self.pool = nn.MaxPool2d(3, stride=2, padding=1)
        widths = (config.stem_channels, *config.stage_channels)
        strides = (1, 2, 2, 2)
        self.stages = nn.ModuleList(
            _stage(config.block, widths[i], widths[i + 1], config.stage_blocks[i], strides[i])
            for i in range(4)
        )


class _UpBlock(nn.Module):
    """Bilinear x2 upsampling to the skip's size, a 3x3 conv, plus the skip (1x1-projected)."""

    def __init__(self, c_in: int, c_skip: int, c_out: int) -> None:
        super().__init__()
        self.conv = _conv_bn_relu(c_in, c_out)
        self.skip = nn.Sequential(nn.Conv2d(c_skip, c_out, 1, bias=False), nn.BatchNorm2d(c_out))
        self.refine = _conv_bn_relu(c_out, c_out)

    def forward(self, x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:
        x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
        return self.refine(F.relu(self.conv(x) + self.skip(skip), inplace=True))


class RedNet(nn.Module):
    """RGB and depth residual encoders fused by addition at each stage; skip-connected decoder.

    Args:
        config: the architecture (see :class:`RedNetConfig`).
    """

    rgb_mean: torch.Tensor
    rgb_std: torch.Tensor
    RGB_MEAN = (0.485, 0.456, 0.406)
    RGB_STD = (0.229, 0.224, 0.225)

    def __init__(self, config: RedNetConfig) -> None:
        super().__init__()
        self.config = config
        self.rgb_encoder = _Encoder(config, 3)
        self.depth_encoder = _Encoder(config, 1)
        enc = config.stage_channels
        dec = config.decoder_channels
        # Skips at strides 16, 8, 4 (fused stages 3, 2, 1) and 2 (fused stem).
        skips = (enc[2], enc[1], enc[0], config.stem_channels)
        ins = (enc[3], dec[0], dec[1], dec[2])
        self.up = nn.ModuleList(_UpBlock(ins[i], skips[i], dec[i]) for i in range(4))
        self.head = nn.Conv2d(dec[3], config.num_classes, 3, padding=1)
        self.register_buffer("rgb_mean", torch.tensor(self.RGB_MEAN).view(1, 3, 1, 1))
        self.register_buffer("rgb_std", torch.tensor(self.RGB_STD).view(1, 3, 1, 1))

    def _normalise(
        self, rgb: torch.Tensor, depth_m: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        rgb_n = (rgb - self.rgb_mean) / self.rgb_std
        depth_n = depth_m.clamp(0.0, self.config.max_depth_m) / self.config.max_depth_m
        return rgb_n, (depth_n - 0.5) / 0.25

    def _encode(self, rgb: torch.Tensor, depth: torch.Tensor) -> list[torch.Tensor]:
        """Fused features at strides 2 (stem), 4, 8, 16, 32."""
        r_enc, d_enc = self.rgb_encoder, self.depth_encoder
        r = r_enc.stem(rgb)
        d = d_enc.stem(depth)
        r = r + d
        fused = [r]
        r, d = r_enc.pool(r), d_enc.pool(d)
        for r_stage, d_stage in zip(r_enc.stages, d_enc.stages, strict=True):
            r = r_stage(r)
            d = d_stage(d)
            r = r + d
            fused.append(r)
        return fused

    def forward(self, rgb: torch.Tensor, depth_m: torch.Tensor) -> torch.Tensor:
        """Per-pixel logits.

        Args:
            rgb: (B, 3, H, W) float in [0, 1].
            depth_m: (B, 1, H, W) float, metres (0 for invalid pixels).

        Returns:
            (B, num_classes, H, W) float logits; class 0 is background.
        """
        rgb_n, depth_n = self._normalise(rgb, depth_m)
        stem, s4, s8, s16, s32 = self._encode(rgb_n, depth_n)
        x = s32
        for up, skip in zip(self.up, (s16, s8, s4, stem), strict=True):
            x = up(x, skip)
        x = F.interpolate(x, size=rgb.shape[-2:], mode="bilinear", align_corners=False)
        logits: torch.Tensor = self.head(x)
        return logits


def count_parameters(model: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
