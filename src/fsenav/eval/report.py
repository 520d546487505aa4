"""Summaries of evaluated episodes: means with 95% confidence intervals, overall and per category.

Success rate intervals are Wilson score intervals (well-behaved at 0 and 1 with few
episodes); SPL, SoftSPL and distance-to-goal intervals use the normal approximation of the
mean, ``mean +- 1.96 * sd / sqrt(n)`` with the sample standard deviation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scipy.stats import binomtest

from fsenav.eval.outcomes import Outcome

Z_95 = 1.959963984540054
"""Two-sided 95% quantile of the standard normal distribution."""

METRIC_KEYS: tuple[str, ...] = ("success", "spl", "soft_spl", "distance_to_goal")
"""Per-episode metrics the report summarises, in table order."""

METRIC_RANGES: dict[str, tuple[float, float]] = {
    "success": (0.0, 1.0),
    "spl": (0.0, 1.0),
    "soft_spl": (0.0, 1.0),
    "distance_to_goal": (0.0, math.inf),
}
"""The values each metric can take (confidence intervals are clipped to them)."""


@dataclass(frozen=True)
class Interval:
    """A mean with its 95% confidence interval."""

    mean: float
    low: float
    high: float

    def as_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "ci95_low": self.low, "ci95_high": self.high}


def wilson_interval(successes: float, n: int) -> Interval:
    """95% Wilson score interval of a proportion ``successes / n`` (scipy's ``binomtest``).

    ``successes`` is a whole count (a sum of 0/1 outcomes, possibly as a float); ``n = 0``
    gives NaNs.

    Raises:
        ValueError: ``successes`` is not a whole number in ``[0, n]``.
    """
    if n <= 0:
        return Interval(math.nan, math.nan, math.nan)
    count = round(successes)
    if abs(count - successes) > 1e-9 or not 0 <= count <= n:
        raise ValueError(f"a Wilson interval needs a whole count in [0, {n}], got {successes}")
    ci = binomtest(count, n).proportion_ci(confidence_level=0.95, method="wilson")
    return Interval(successes / n, max(0.0, float(ci.low)), min(1.0, float(ci.high)))


def mean_interval(
    values: Sequence[float], low_bound: float = -math.inf, high_bound: float = math.inf
) -> Interval:
    """Mean and normal-approximation 95% interval (zero width for a single value).

    The interval is clipped to ``[low_bound, high_bound]``, the range the metric can take
    (SPL lies in [0, 1], distances are >= 0).
    """
    n = len(values)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan)
    mean = sum(values) / n
    if n == 1:
        return Interval(mean, mean, mean)
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    half = Z_95 * math.sqrt(var / n)
    return Interval(mean, max(low_bound, mean - half), min(high_bound, mean + half))


def summarize(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Means of :data:`METRIC_KEYS` (plus their intervals) over episode records.

    Each record needs the keys of :data:`METRIC_KEYS`; ``success`` is 0/1 (or bool). Other
    numeric keys present in every record (e.g. ``success_at_end``) are averaged too.
    """
    n = len(records)
    summary: dict[str, Any] = {"episodes": n}
    intervals: dict[str, dict[str, float]] = {}
    for key in METRIC_KEYS:
        values = [float(r[key]) for r in records]
        if key == "success":
            interval = wilson_interval(sum(values), n)
        else:
            interval = mean_interval(values, *METRIC_RANGES[key])
        summary[key] = interval.mean
        intervals[key] = interval.as_dict()
    extra = _shared_numeric_keys(records) - set(METRIC_KEYS)
    for key in sorted(extra):
        summary[key] = sum(float(r[key]) for r in records) / n
    summary["ci95"] = intervals
    return summary


def _shared_numeric_keys(records: Sequence[Mapping[str, Any]]) -> set[str]:
    if not records:
        return set()
    keys = {
        k for k, v in records[0].items() if isinstance(v, int | float) and not isinstance(v, bool)
    }
    keys |= {k for k, v in records[0].items() if isinstance(v, bool)}
    for r in records[1:]:
        keys &= {k for k, v in r.items() if isinstance(v, int | float | bool)}
    return keys - {"episode_id", "seed", "start_floor", "goal_floor", "end_floor"}  # ids


def group_records(
    records: Sequence[Mapping[str, Any]], key: str
) -> dict[str, list[Mapping[str, Any]]]:
    """Records per distinct value of ``key`` (as a string), values sorted, order kept within."""
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault(str(r[key]), []).append(r)
    return {name: groups[name] for name in sorted(groups)}


def summarize_by(records: Sequence[Mapping[str, Any]], key: str) -> dict[str, dict[str, Any]]:
    """:func:`summarize` per distinct value of ``key`` (e.g. ``object_category``), sorted."""
    return {name: summarize(group) for name, group in group_records(records, key).items()}


FLOOR_GROUPS: tuple[str, str] = ("same_floor", "cross_floor")
"""The episode groups of :func:`summarize_by_floor`: goal on the start's storey or not."""


def summarize_by_floor(records: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]] | None:
    """:func:`summarize` of the same-floor and of the cross-floor episodes (the records'
    ``cross_floor``, which the runner writes for a multi-floor house), each group present
    only when it has episodes; None when no record says ``cross_floor`` (a single-floor run).

    Records without ``cross_floor`` in a run where others have it are left out of both.
    """
    groups: dict[str, list[Mapping[str, Any]]] = {name: [] for name in FLOOR_GROUPS}
    for r in records:
        if "cross_floor" in r:
            groups[FLOOR_GROUPS[int(bool(r["cross_floor"]))]].append(r)
    if not any(groups.values()):
        return None
    return {name: summarize(group) for name, group in groups.items() if group}


def _cell(summary: Mapping[str, Any], key: str, digits: int) -> str:
    ci = summary["ci95"][key]
    return f"{ci['mean']:.{digits}f} [{ci['ci95_low']:.{digits}f}, {ci['ci95_high']:.{digits}f}]"


def markdown_table(
    rows: Mapping[str, Mapping[str, Any]],
    first_column: str = "method",
    extra_columns: Sequence[str] = (),
) -> str:
    """A Markdown table of SR, SPL, SoftSPL and DTG (m) with 95% intervals, one row per entry.

    ``extra_columns`` names further means to show without intervals (e.g. a labelled
    ``success_at_end`` column for the reference code's looser success count).
    """
    header = [first_column, "episodes", "SR", "SPL", "SoftSPL", "DTG (m)", *extra_columns]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, s in rows.items():
        cells = [
            name,
            str(s["episodes"]),
            _cell(s, "success", 3),
            _cell(s, "spl", 3),
            _cell(s, "soft_spl", 3),
            _cell(s, "distance_to_goal", 2),
        ]
        cells += [f"{s.get(col, math.nan):.3f}" for col in extra_columns]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def outcome_table(rows: Mapping[str, Mapping[str, int]], first_column: str = "method") -> str:
    """A Markdown table of episode outcomes, one row per entry, one column per class.

    Args:
        rows: name -> episodes per class (:func:`fsenav.eval.outcomes.outcome_counts`).
        first_column: the header of the names' column.

    Returns:
        Columns: the name, the episodes, then each class of
        :class:`fsenav.eval.outcomes.Outcome` in precedence order as ``count (percent)``
        (``goal_on_another_floor`` only when a row has it: a multi-floor run).
    """
    shown = [
        o
        for o in Outcome
        if o is not Outcome.GOAL_ON_ANOTHER_FLOOR or any(o.value in c for c in rows.values())
    ]
    header = [first_column, "episodes", *(o.value for o in shown)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, counts in rows.items():
        total = sum(counts.values())
        cells = [name, str(total)]
        for outcome in shown:
            n = counts.get(outcome.value, 0)
            cells.append(f"{n} ({100.0 * n / total:.1f}%)" if total else "0")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


PAPER_TABLE_I: dict[str, dict[str, float]] = {
    "random-walk": {"gibson_sr": 0.030, "gibson_spl": 0.030, "hm3d_sr": 0.000, "hm3d_spl": 0.000},
    "frontier": {"gibson_sr": 0.417, "gibson_spl": 0.214, "hm3d_sr": 0.237, "hm3d_spl": 0.123},
    "random-sample": {"gibson_sr": 0.544, "gibson_spl": 0.288, "hm3d_sr": 0.300, "hm3d_spl": 0.143},
    "semexp": {"gibson_sr": 0.652, "gibson_spl": 0.336, "hm3d_sr": 0.379, "hm3d_spl": 0.188},
    "fse": {"gibson_sr": 0.715, "gibson_spl": 0.360, "hm3d_sr": 0.538, "hm3d_spl": 0.246},
    "fse-no-policy": {"hm3d_sr": 0.465, "hm3d_spl": 0.217},
    "fse-no-frontier-map": {"hm3d_sr": 0.470, "hm3d_spl": 0.218},
    "fse@gt": {"hm3d_sr": 0.640, "hm3d_spl": 0.329},
}
"""The paper's Table I (Gibson, HM3D) and Table II (HM3D ablations), by fsenav method name;
``method@seg`` keys hold a row the paper reports for one segmenter only (FSE with ground
truth)."""


def verification_table(
    summaries: Mapping[str, Mapping[str, Any]], first_column: str = "method"
) -> str:
    """A Markdown table of each run's verification sums (``summary["verification"]``, see
    :func:`fsenav.eval.outcomes.verification_summary`); a run without verification shows
    ``off``."""
    header = [first_column, "verifications", "confirmed", "rejected", "episodes with a "
              "rejection", "phase steps (share of all steps)"]  # fmt: skip
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, summary in summaries.items():
        v = summary.get("verification")
        if v is None:
            lines.append(f"| {name} | off | | | | |")
            continue
        lines.append(
            f"| {name} | {v['phases']} | {v['confirmed']} | {v['rejected']} | "
            f"{v['episodes_with_rejection']} | {v['phase_steps']} ({v['phase_step_share']:.1%}) |"
        )
    return "\n".join(lines) + "\n"


def paper_figures(method: str, seg: str = "") -> dict[str, float]:
    """The paper's figures for a run of ``method`` with segmenter ``seg`` (empty if none)."""
    return PAPER_TABLE_I.get(f"{method}@{seg}") or PAPER_TABLE_I.get(method, {})


def run_settings(summary: Mapping[str, Any]) -> str:
    """What a run set apart from the defaults, from its ``summary.json`` ``config``: the noise
    preset, verification off, the depth filter on, a checkpoint (by file name); empty if
    none (or for a summary without its config)."""
    config = summary.get("config")
    if not isinstance(config, Mapping):
        return ""
    parts = []
    if config.get("noise", "none") != "none":
        parts.append(f"noise {config['noise']}")
    agent = config.get("agent")
    agent = agent if isinstance(agent, Mapping) else {}
    if agent.get("verify", {}).get("enabled") is False:
        parts.append("no verification")
    if agent.get("depth_filter", {}).get("enabled") is True:
        parts.append("depth filter")
    if config.get("checkpoint"):
        parts.append(f"`{Path(str(config['checkpoint'])).name}`")
    return ", ".join(parts)


def floor_table(summaries: Mapping[str, Mapping[str, Any]], first_column: str = "run") -> str:
    """SR, SPL, SoftSPL and DTG of each run's same- and cross-floor episodes, one row per run
    and group (``summary["by_floor"]``, :func:`summarize_by_floor`); empty when no run has
    them."""
    rows = {
        f"{name} ({group.replace('_', '-')})": s["by_floor"][group]
        for name, s in summaries.items()
        for group in FLOOR_GROUPS
        if group in (s.get("by_floor") or {})
    }
    return markdown_table(rows, first_column) if rows else ""


def comparison_table(summaries: Sequence[Mapping[str, Any]]) -> str:
    """One row per evaluated run (``summary.json`` of ``fsenav eval``) beside the paper's figures.

    Columns: the run's settings apart from the defaults (:func:`run_settings`), our SR / SPL /
    SoftSPL / DTG with 95% intervals, the looser no-STOP success count, and the paper's Gibson
    and HM3D SR / SPL for the same method (blank where it has none).
    """
    header = [
        "method",
        "seg",
        "settings",
        "episodes",
        "SR",
        "SPL",
        "SoftSPL",
        "DTG (m)",
        "SR no-STOP",
        "paper Gibson SR / SPL",
        "paper HM3D SR / SPL",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for s in summaries:
        paper = paper_figures(str(s["method"]), str(s.get("seg", "")))
        gibson = (
            f"{paper['gibson_sr']:.3f} / {paper['gibson_spl']:.3f}" if "gibson_sr" in paper else ""
        )
        hm3d = f"{paper['hm3d_sr']:.3f} / {paper['hm3d_spl']:.3f}" if "hm3d_sr" in paper else ""
        cells = [
            str(s["method"]),
            str(s.get("seg", "")),
            run_settings(s),
            str(s["episodes"]),
            _cell(s, "success", 3),
            _cell(s, "spl", 3),
            _cell(s, "soft_spl", 3),
            _cell(s, "distance_to_goal", 2),
            f"{s.get('success_no_stop', math.nan):.3f}",
            gibson,
            hm3d,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
