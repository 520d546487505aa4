"""MP4 writing that never leaves a half-written video behind."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from numpy.typing import NDArray

from fsenav.io.atomic import atomic_path


def _even(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """Crop to even width and height (H.264 with yuv420p needs them)."""
    h, w = image.shape[:2]
    return image[: h - h % 2, : w - w % 2]


def write_mp4(path: Path | str, frames: Iterable[NDArray[np.uint8]], fps: float = 10.0) -> int:
    """Encode uint8 RGB frames (all of one size) as H.264 MP4, atomically; returns the count."""
    count = 0
    with atomic_path(path, suffix=".mp4") as tmp:
        writer = imageio.get_writer(
            tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            macro_block_size=1,
            ffmpeg_log_level="error",
            output_params=["-pix_fmt", "yuv420p"],
        )
        try:
            for frame in frames:
                writer.append_data(_even(np.ascontiguousarray(frame)))
                count += 1
        finally:
            writer.close()
    return count
