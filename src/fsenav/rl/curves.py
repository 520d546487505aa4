"""Learning curves of one or more training folders as one PNG (matplotlib, headless).

Reads ``OUT/monitor/run*.monitor.csv`` (one row per finished episode: return ``r``, global steps
``l``, ``success``, ``spl``, ``episode_frames``) and ``OUT/logs/run*/progress.csv`` (one row per
update: ``charts/frames``, ``train/value_loss``, ...). Episode panels are plotted against the
cumulative frames of the finished episodes: the raw episodes as faint dots, a trailing moving
average as the line. Several folders (FSE beside SemExp) share the axes, one colour each.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from fsenav.io.atomic import atomic_path

EPISODE_PANELS: tuple[tuple[str, str], ...] = (
    ("r", "episode return"),
    ("success", "success rate"),
    ("spl", "SPL"),
)
"""Monitor columns drawn as moving averages, with their panel titles."""

SCALAR_PANELS: tuple[tuple[str, str], ...] = (
    ("train/value_loss", "value loss"),
    ("train/entropy_loss", "entropy loss"),
    ("train/explained_variance", "explained variance"),
    ("train/approx_kl", "approximate KL"),
)
"""Logged per-update scalars drawn as they are, with their panel titles."""


def read_monitor(out_dir: Path | str) -> dict[str, NDArray[np.float64]]:
    """Episode columns of every run, in run order, plus ``frames`` (cumulative)."""
    rows: list[dict[str, str]] = []
    for path in sorted((Path(out_dir) / "monitor").glob("run*.monitor.csv")):
        with open(path, encoding="utf-8") as f:
            lines = [line for line in f if not line.startswith("#")]
        rows += list(csv.DictReader(lines))
    keys = ("r", "success", "spl", "episode_frames")
    cols = {k: np.array([float(r[k]) for r in rows if r.get(k) not in (None, "")]) for k in keys}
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


SUMMARY_SCALARS: tuple[tuple[str, str], ...] = (
    ("train/approx_kl", "approx_kl"),
    ("train/clip_fraction", "clip_fraction"),
    ("train/explained_variance", "explained_variance"),
    ("train/value_loss", "value_loss"),
    ("train/entropy_loss", "entropy_loss"),
)
"""Per-update scalars :func:`summarize_run` reports (median over its last updates)."""


@dataclass(frozen=True)
class RunSummary:
    """What a training folder's logs say about whether PPO is learning."""

    run: str
    frames: int
    """Frames of the finished episodes."""
    episodes: int
    updates: int
    """Updates with logged losses."""
    success_first: float
    """Success rate of the first ``window`` episodes."""
    success_last: float
    """Success rate of the last ``window`` episodes."""
    spl_first: float
    spl_last: float
    window: int
    """Episodes (first and last) and updates (last) summarised."""
    medians: dict[str, float]
    """Median of each :data:`SUMMARY_SCALARS` over the last ``window`` updates."""
    frames_per_s: float
    """The last run's frames per wall second since it started (``charts/frames_per_s``)."""


def summarize_run(out_dir: Path | str, window: int = 100) -> RunSummary:
    """Success and SPL of the first and last ``window`` episodes and the medians of PPO's
    diagnostics over the last ``window`` updates (NaN where a run has none yet)."""
    ep = read_monitor(out_dir)
    n = len(ep["success"])

    def mean(values: NDArray[np.float64]) -> float:
        return float(np.mean(values)) if len(values) else float("nan")

    medians: dict[str, float] = {}
    updates = 0
    for key, name in SUMMARY_SCALARS:
        _, ys = read_progress(out_dir, key)
        updates = max(updates, len(ys))
        medians[name] = float(np.median(ys[-window:])) if len(ys) else float("nan")
    _, speed = read_progress(out_dir, "charts/frames_per_s")
    return RunSummary(
        run=str(out_dir),
        frames=int(ep["frames"][-1]) if n else 0,
        episodes=n,
        updates=updates,
        success_first=mean(ep["success"][:window]),
        success_last=mean(ep["success"][-window:]),
        spl_first=mean(ep["spl"][:window]),
        spl_last=mean(ep["spl"][-window:]),
        window=window,
        medians=medians,
        frames_per_s=float(speed[-1]) if len(speed) else float("nan"),
    )


def summary_table(summaries: Sequence[RunSummary]) -> str:
    """A markdown table of :func:`summarize_run` results, one row per run."""
    w = summaries[0].window if summaries else 0
    head = (
        f"| run | frames | frames/s | episodes | updates | SR first / last {w} | "
        f"SPL first / last {w} | "
        + " | ".join(f"{name} (median, last {w})" for _, name in SUMMARY_SCALARS)
        + " |"
    )
    rows = [head, "|" + "---|" * (7 + len(SUMMARY_SCALARS))]
    for s in summaries:
        cells = [
            s.run,
            f"{s.frames:,}",
            f"{s.frames_per_s:.0f}",
            str(s.episodes),
            str(s.updates),
            f"{s.success_first:.3f} / {s.success_last:.3f}",
            f"{s.spl_first:.3f} / {s.spl_last:.3f}",
            *(f"{s.medians[name]:.3g}" for _, name in SUMMARY_SCALARS),
        ]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def moving_average(values: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """Trailing mean over up to ``window`` values (same length as ``values``)."""
    if len(values) == 0:
        return values
    csum = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, len(values) + 1)
    lo = np.maximum(idx - window, 0)
    return (csum[idx] - csum[lo]) / (idx - lo)


def plot_learning_curves(
    out_dirs: Path | str | Sequence[Path | str],
    target: Path | str | None = None,
    window: int = 50,
    labels: Sequence[str] | None = None,
) -> Path:
    """Write the learning curves of one or more runs; returns the PNG's path.

    Args:
        out_dirs: one training folder, or several drawn on shared axes.
        target: the PNG (default: ``OUT/curves.png`` of the first folder).
        window: episodes in the moving average.
        labels: legend names (default: the folder names).
    """
    matplotlib.use("Agg")

    dirs = [Path(out_dirs)] if isinstance(out_dirs, str | Path) else [Path(d) for d in out_dirs]
    names = list(labels) if labels is not None else [d.name for d in dirs]
    dest = Path(target) if target is not None else dirs[0] / "curves.png"
    n_panels = len(EPISODE_PANELS) + len(SCALAR_PANELS)
    fig, axes = plt.subplots(
        (n_panels + 1) // 2, 2, figsize=(11, 3.0 * ((n_panels + 1) // 2)), squeeze=False
    )
    flat = axes.ravel()
    for k, (run_dir, name) in enumerate(zip(dirs, names, strict=True)):
        colour = f"C{k}"
        ep = read_monitor(run_dir)
        for ax, (key, title) in zip(flat, EPISODE_PANELS, strict=False):
            if len(ep[key]) == len(ep["frames"]) and len(ep[key]):
                ax.scatter(ep["frames"], ep[key], s=3, alpha=0.15, color=colour, linewidths=0)
                ax.plot(ep["frames"], moving_average(ep[key], window), color=colour, label=name)
            ax.set_title(f"{title} (moving mean of {window} episodes)", fontsize=9)
        for ax, (key, title) in zip(flat[len(EPISODE_PANELS) :], SCALAR_PANELS, strict=False):
            xs, ys = read_progress(run_dir, key)
            if len(xs):
                ax.plot(xs, ys, color=colour, label=name, linewidth=1)
            ax.set_title(f"{title} (per update)", fontsize=9)
    for ax in flat[:n_panels]:
        ax.set_xlabel("frames (low-level steps)", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
        if ax.has_data():
            ax.legend(fontsize=8, loc="best")
        else:
            ax.text(0.5, 0.5, "no data yet", ha="center", va="center", transform=ax.transAxes)
    for ax in flat[n_panels:]:
        ax.axis("off")
    fig.tight_layout()
    with atomic_path(dest, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    return dest
