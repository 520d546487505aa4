"""Learning curves of a training folder as one PNG (no plotting library needed).

Reads ``OUT/monitor/run*.monitor.csv`` (one row per finished episode: return ``r``, global steps
``l``, ``success``, ``spl``, ``episode_frames``) and ``OUT/logs/run*/progress.csv`` (one row per
update: ``charts/frames``, ``train/value_loss``, ...). Episode panels are plotted against the
cumulative frames of the finished episodes, with a moving average.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

PANEL_W, PANEL_H, MARGIN = 520, 260, 48


def read_monitor(out_dir: Path | str) -> dict[str, NDArray[np.float64]]:
    """Episode columns of every run, in run order, plus ``frames`` (cumulative)."""
    rows: list[dict[str, str]] = []
    for path in sorted((Path(out_dir) / "monitor").glob("run*.monitor.csv")):
        with open(path, encoding="utf-8") as f:
            lines = [line for line in f if not line.startswith("#")]
        rows += list(csv.DictReader(lines))
    cols = {k: np.array([float(r[k]) for r in rows]) for k in ("r", "success", "episode_frames")}
    cols["frames"] = np.cumsum(cols["episode_frames"])
    return cols


def read_progress(out_dir: Path | str, key: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(frames, values)`` of a logged scalar over every run (rows without it skipped)."""
    xs, ys = [], []
    for path in sorted((Path(out_dir) / "logs").glob("run*/progress.csv")):
        with open(path, encoding="utf-8") as f:
            for row in csv.DictReader(f):
                if row.get(key) and row.get("charts/frames"):
                    xs.append(float(row["charts/frames"]))
                    ys.append(float(row[key]))
    return np.array(xs), np.array(ys)


def moving_average(values: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """Trailing mean over up to ``window`` values (same length as ``values``)."""
    if len(values) == 0:
        return values
    csum = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, len(values) + 1)
    lo = np.maximum(idx - window, 0)
    return (csum[idx] - csum[lo]) / (idx - lo)


def _panel(title: str, x: NDArray[np.float64], y: NDArray[np.float64]) -> Image.Image:
    img = Image.new("RGB", (PANEL_W, PANEL_H), "white")
    draw = ImageDraw.Draw(img)
    draw.text((MARGIN, 8), title, fill="black")
    x0, y0, x1, y1 = MARGIN, 28, PANEL_W - 12, PANEL_H - 28
    draw.rectangle((x0, y0, x1, y1), outline="gray")
    if len(x) == 0:
        draw.text((x0 + 10, y0 + 10), "no data yet", fill="gray")
        return img
    lo, hi = float(np.min(y)), float(np.max(y))
    hi = hi if hi > lo else lo + 1.0
    xmax = float(np.max(x)) if np.max(x) > 0 else 1.0
    px = x0 + (x / xmax) * (x1 - x0)
    py = y1 - (y - lo) / (hi - lo) * (y1 - y0)
    draw.line(list(zip(px.tolist(), py.tolist(), strict=True)), fill=(30, 90, 200), width=2)
    draw.text((4, y0), f"{hi:.3g}", fill="black")
    draw.text((4, y1 - 10), f"{lo:.3g}", fill="black")
    draw.text((x1 - 90, y1 + 6), f"{xmax:.3g} frames", fill="black")
    return img


def plot_learning_curves(
    out_dir: Path | str, window: int = 20, scalars: Sequence[str] = ("train/value_loss",)
) -> Path:
    """Write ``OUT/curves.png``: episode return and success (moving averages), and losses."""
    out = Path(out_dir)
    ep = read_monitor(out)
    panels = [
        _panel(f"episode return (mean of {window})", ep["frames"], moving_average(ep["r"], window)),
        _panel(
            f"success rate (mean of {window})",
            ep["frames"],
            moving_average(ep["success"], window),
        ),
    ]
    panels += [_panel(key, *read_progress(out, key)) for key in scalars]
    sheet = Image.new("RGB", (PANEL_W, PANEL_H * len(panels)), "white")
    for k, panel in enumerate(panels):
        sheet.paste(panel, (0, k * PANEL_H))
    target = out / "curves.png"
    sheet.save(target)
    return target
