"""Sensor frames side by side: RGB | depth | semantic, as one uint8 image."""

from __future__ import annotations

from pathlib import Path

import cv2
import imageio.v3 as iio
import numpy as np
from numpy.typing import NDArray

from fsenav.core.categories import CATEGORIES
from fsenav.io.atomic import atomic_path
from fsenav.viz.palette import category_lut, colorize_semantic


def colorize_depth(depth_m: NDArray[np.floating], max_m: float = 5.0) -> NDArray[np.uint8]:
    """(H, W) or (H, W, 1) depth in metres -> (H, W, 3) uint8 (near bright, far dark, 0 black)."""
    d = np.asarray(depth_m, np.float32).reshape(depth_m.shape[0], depth_m.shape[1])
    scaled = np.clip(d / max_m, 0.0, 1.0)
    gray = ((1.0 - scaled) * 255.0).astype(np.uint8)
    colored = cv2.applyColorMap(gray, cv2.COLORMAP_INFERNO)[..., ::-1]
    colored[d <= 0] = 0
    return np.ascontiguousarray(colored)


def _label(img: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    out = img.copy()
    scale = max(0.4, img.shape[1] / 900.0)
    cv2.putText(
        out,
        text,
        (8, int(24 * scale) + 4),
        cv2.FONT_HERSHEY_SIMPLEX,
        scale,
        (0, 0, 0),
        3,
        cv2.LINE_AA,
    )
    cv2.putText(
        out,
        text,
        (8, int(24 * scale) + 4),
        cv2.FONT_HERSHEY_SIMPLEX,
        scale,
        (255, 255, 255),
        1,
        cv2.LINE_AA,
    )
    return out


def semantic_legend(category_ids: NDArray[np.integer], height_px: int) -> NDArray[np.uint8]:
    """A white strip naming the categories present in ``category_ids`` with their colours."""
    present = [int(c) for c in np.unique(category_ids) if 0 < int(c) <= len(CATEGORIES)]
    strip = np.full((height_px, 170, 3), 255, np.uint8)
    lut = category_lut()
    for row, cat in enumerate(present):
        y = 10 + row * 20
        if y + 14 > height_px:
            break
        strip[y : y + 14, 8:22] = lut[cat]
        cv2.putText(
            strip,
            CATEGORIES[cat - 1],
            (28, y + 12),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.45,
            (0, 0, 0),
            1,
            cv2.LINE_AA,
        )
    return strip


def sensor_panel(
    rgb: NDArray[np.uint8],
    depth_m: NDArray[np.floating],
    category_ids: NDArray[np.integer] | None = None,
    max_depth_m: float = 5.0,
) -> NDArray[np.uint8]:
    """RGB, depth and (if given) the semantic frame with a legend, side by side."""
    h = rgb.shape[0]
    tiles = [_label(rgb, "rgb"), _label(colorize_depth(depth_m, max_depth_m), "depth")]
    if category_ids is not None:
        ids = np.asarray(category_ids).reshape(h, -1)
        tiles.append(_label(colorize_semantic(ids), "semantic"))
        tiles.append(semantic_legend(ids, h))
    return np.concatenate(tiles, axis=1)


def save_png(path: Path | str, image: NDArray[np.uint8]) -> None:
    """Write a uint8 RGB image as PNG, atomically."""
    with atomic_path(path, suffix=".png") as tmp:
        iio.imwrite(tmp, image, extension=".png")
