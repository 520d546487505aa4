"""Choosing the verification thresholds on recorded evidence (``fsenav tune verify``).

A verification phase (:mod:`fsenav.verification`) confirms a goal component when the views'
pooled goal pixels (those scored as the goal at or above a score threshold) and their share
among the counted pixels reach two thresholds. Choosing the
thresholds needs labelled evidence: what true goals and false detections look like to the rule.
An evaluation run with verification on and both thresholds at 0 (``fsenav eval --verify
--verify-min-goal-pixels 0 --verify-min-goal-share 0``) confirms every component it views, so
each episode that calls STOP ends on one recorded verdict, and the episode's outcome labels it:

* ``success`` or ``stop_near_goal`` (within 1 m of a goal view point): the component was a true
  goal;
* ``false_positive_stop``: it was not.

A verdict the recording run rejected (no view within the phase's step bound, or no counted
pixel) has no label and is counted apart. :func:`sweep` then scores every triple of a grid of
thresholds (score, pixels, share) on those samples, and :func:`choose` picks one by the stated
rule. The score axis needs each verdict's goal pixels at several scores
(:data:`fsenav.verification.SCORE_LADDER`, recorded since the score threshold became a setting);
an older recording offers only the score it ran at. The samples are
one verdict per episode (the first component it stopped at): a component that a threshold would
reject ends no episode in the recording, so what the agent does after a rejection is not
simulated here; the val run that follows measures that.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from fsenav.core.errors import FsenavError
from fsenav.eval.outcomes import Outcome, record_outcome

TRUE_GOAL_OUTCOMES = frozenset({Outcome.SUCCESS, Outcome.STOP_NEAR_GOAL})
"""Outcomes of an episode whose final STOP was at a true goal."""

PIXEL_GRID: tuple[int, ...] = (0, 50, 100, 200, 300, 400, 600, 800, 1200, 1600, 3200)
"""Default candidates of ``min_goal_pixels`` (pooled over the views, 160x120 frames)."""

SHARE_GRID: tuple[float, ...] = (0.0, 0.01, 0.02, 0.03, 0.05, 0.08, 0.12, 0.2)
"""Default candidates of ``min_goal_share``."""


class TuningInputError(FsenavError):
    """A run that cannot label verification evidence (the message says how to record one)."""


@dataclass(frozen=True)
class EvidenceSample:
    """One labelled verdict: what the rule saw of a component, and whether it was a goal.

    Attributes:
        goal_pixels: goal-scored pixels pooled over the views (at the recording's score).
        component_pixels: pixels counted on the component.
        true_goal: the episode's STOP at this component was at a true goal.
        episode_id: the episode it comes from.
        goal_pixels_by_score: score threshold -> goal pixels at it (the recording's own score
            included).
    """

    goal_pixels: int
    component_pixels: int
    true_goal: bool
    episode_id: str
    goal_pixels_by_score: Mapping[float, int] = field(default_factory=dict)

    @property
    def share(self) -> float:
        """Goal pixels over counted pixels (0 without counted pixels)."""
        return self.goal_pixels / self.component_pixels if self.component_pixels else 0.0

    def passes(
        self, min_goal_pixels: int, min_goal_share: float, score: float | None = None
    ) -> bool:
        """The rule of :func:`fsenav.verification.confirms` at these thresholds (goal pixels
        counted at ``score``; None: at the recording's)."""
        if self.component_pixels == 0:
            return False
        goal = self.goal_pixels if score is None else self.goal_pixels_by_score[score]
        return goal >= min_goal_pixels and goal / self.component_pixels >= min_goal_share


@dataclass(frozen=True)
class RecordedEvidence:
    """The labelled samples of one or more recording runs.

    Attributes:
        samples: one per episode that ended in a confirmed STOP.
        unlabelled: verdicts the recording rejected (no view in the step bound or no pixel).
        episodes: episodes read.
    """

    samples: tuple[EvidenceSample, ...]
    unlabelled: int
    episodes: int


def check_recording_config(verify: Mapping[str, Any], where: str) -> None:
    """Refuse a run whose verification could reject a component by the thresholds.

    Args:
        verify: the ``agent.verify`` part of the run's ``summary.json`` config.
        where: the run's name for the message.

    Raises:
        TuningInputError: verification was off or a threshold above 0.
    """
    recording = (
        verify.get("enabled") is True
        and verify.get("min_goal_pixels") == 0
        and verify.get("min_goal_share") == 0
    )
    if not recording:
        raise TuningInputError(
            f"{where}: not a recording run (needs verification on with both thresholds 0: "
            "fsenav eval --verify --verify-min-goal-pixels 0 --verify-min-goal-share 0 ...)"
        )


def recorded_score(agent: Mapping[str, Any]) -> float:
    """The score threshold a run counted its goal pixels at, from the ``agent`` part of its
    ``summary.json`` config (runs before it was a verification setting used the mapper's)."""
    verify = agent.get("verify") or {}
    if "score_threshold" in verify:
        return float(verify["score_threshold"])
    return float((agent.get("mapper") or {}).get("category_score_threshold", 0.8))


def labelled_evidence(
    records: Sequence[Mapping[str, Any]], score: float | None = None
) -> RecordedEvidence:
    """The labelled samples of a recording run's ``episodes.jsonl`` records.

    An episode contributes its last verdict when it ended by STOP with that verdict confirmed;
    rejected verdicts are counted as unlabelled. An episode without verdicts (it never reached
    a goal) contributes nothing. ``score`` is the run's own score threshold
    (:func:`recorded_score`): its goal pixels join the verdict's ladder under it.
    """
    samples: list[EvidenceSample] = []
    unlabelled = 0
    for record in records:
        verdicts = record.get("verdicts") or []
        unlabelled += sum(1 for v in verdicts if not v["confirmed"])
        if not verdicts or not verdicts[-1]["confirmed"] or not record.get("called_stop"):
            continue
        last = verdicts[-1]
        ladder = {float(k): int(v) for k, v in (last.get("goal_pixels_by_score") or {}).items()}
        if score is not None:
            ladder[float(score)] = int(last["goal_pixels"])
        samples.append(
            EvidenceSample(
                goal_pixels=int(last["goal_pixels"]),
                component_pixels=int(last["component_pixels"]),
                true_goal=record_outcome(record) in TRUE_GOAL_OUTCOMES,
                episode_id=str(record["episode_id"]),
                goal_pixels_by_score=ladder,
            )
        )
    return RecordedEvidence(tuple(samples), unlabelled, len(records))


def merge_evidence(parts: Sequence[RecordedEvidence]) -> RecordedEvidence:
    """Several runs' evidence as one."""
    return RecordedEvidence(
        tuple(s for p in parts for s in p.samples),
        sum(p.unlabelled for p in parts),
        sum(p.episodes for p in parts),
    )


def common_scores(samples: Sequence[EvidenceSample]) -> list[float]:
    """The score thresholds every sample has goal pixels at, ascending."""
    if not samples:
        return []
    common = set(samples[0].goal_pixels_by_score)
    for sample in samples[1:]:
        common &= set(sample.goal_pixels_by_score)
    return sorted(common)


@dataclass(frozen=True)
class ThresholdScore:
    """How one pair of thresholds sorts the samples.

    Attributes:
        min_goal_pixels: the pixel threshold.
        min_goal_share: the share threshold.
        score_threshold: the score goal pixels are counted at (None: the recording's).
        true_kept: true goals the pair confirms.
        false_accepted: false detections the pair confirms.
        true_total: true goals among the samples.
        false_total: false detections among the samples.
    """

    min_goal_pixels: int
    min_goal_share: float
    score_threshold: float | None
    true_kept: int
    false_accepted: int
    true_total: int
    false_total: int

    @property
    def true_kept_share(self) -> float:
        """True goals confirmed over true goals (1 without true goals)."""
        return self.true_kept / self.true_total if self.true_total else 1.0


def sweep(
    samples: Sequence[EvidenceSample],
    pixel_grid: Sequence[int] = PIXEL_GRID,
    share_grid: Sequence[float] = SHARE_GRID,
    score_grid: Sequence[float | None] = (None,),
) -> list[ThresholdScore]:
    """Every triple of the grids scored on ``samples`` (scores major, then pixels, then shares,
    ascending; a score of None counts at the recording's own score).

    Raises:
        TuningInputError: a score some sample has no goal pixels at.
    """
    available = common_scores(samples)
    missing = [v for v in score_grid if v is not None and v not in available]
    if missing:
        raise TuningInputError(
            f"score {missing[0]:g} was not recorded for every verdict; recorded: "
            + (", ".join(f"{v:g}" for v in available) or "none")
        )
    true_total = sum(s.true_goal for s in samples)
    false_total = len(samples) - true_total
    scores = []
    ordered = [v for v in score_grid if v is None][:1] + sorted(
        {v for v in score_grid if v is not None}
    )
    for score in ordered:
        for pixels in sorted(set(pixel_grid)):
            for share in sorted(set(share_grid)):
                passed = [s for s in samples if s.passes(pixels, share, score)]
                kept = sum(s.true_goal for s in passed)
                scores.append(
                    ThresholdScore(
                        pixels, share, score, kept, len(passed) - kept, true_total, false_total
                    )
                )
    return scores


def choose(scores: Sequence[ThresholdScore], min_true_kept: float) -> ThresholdScore:
    """The pair of thresholds the rule picks.

    Among the pairs that confirm at least ``min_true_kept`` of the true goals, the ones that
    confirm the fewest false detections; of those, the ones that keep the most true goals;
    of those (a band of equally good triples), the median score threshold, then the median
    pixel threshold among the triples at that score, then the median share threshold among
    those at that pixel threshold, so that the choice sits inside the band rather than on its
    edge next to a sample (lower medians).

    Raises:
        TuningInputError: no score, or no pair keeps ``min_true_kept`` of the true goals.
    """
    if not scores:
        raise TuningInputError("no threshold pair to choose from")
    eligible = [s for s in scores if s.true_kept_share >= min_true_kept - 1e-12]
    if not eligible:
        raise TuningInputError(f"no threshold pair keeps {min_true_kept:.0%} of the true goals")
    fewest = min(s.false_accepted for s in eligible)
    best = [s for s in eligible if s.false_accepted == fewest]
    most = max(s.true_kept for s in best)
    band = [s for s in best if s.true_kept == most]
    score_values = sorted({s.score_threshold for s in band}, key=_none_first)
    score = score_values[(len(score_values) - 1) // 2]
    band = [s for s in band if s.score_threshold == score]
    pixel_values = sorted({s.min_goal_pixels for s in band})
    pixels = pixel_values[(len(pixel_values) - 1) // 2]
    at_pixels = sorted((s for s in band if s.min_goal_pixels == pixels), key=_share)
    return at_pixels[(len(at_pixels) - 1) // 2]


def _share(score: ThresholdScore) -> float:
    return score.min_goal_share


def _none_first(value: float | None) -> float:
    return -1.0 if value is None else value


def best_per_score(
    scores: Sequence[ThresholdScore], min_true_kept: float
) -> list[tuple[float | None, ThresholdScore | None]]:
    """For each score threshold of ``scores``, the pair :func:`choose` picks at it (None where
    no pair keeps ``min_true_kept``), ascending."""
    out: list[tuple[float | None, ThresholdScore | None]] = []
    for value in sorted({s.score_threshold for s in scores}, key=_none_first):
        at = [s for s in scores if s.score_threshold == value]
        try:
            out.append((value, choose(at, min_true_kept)))
        except TuningInputError:
            out.append((value, None))
    return out


def score_table(
    per_score: Sequence[tuple[float | None, ThresholdScore | None]],
    chosen: ThresholdScore | None = None,
) -> str:
    """A Markdown table of :func:`best_per_score`: one row per score threshold, its best pair
    and what it keeps and accepts (the chosen row in bold)."""
    lines = [
        "| min score | min goal pixels | min share | true kept | false accepted |",
        "|---|---|---|---|---|",
    ]
    for value, best in per_score:
        name = "recorded" if value is None else f"{value:g}"
        if best is None:
            lines.append(f"| {name} | | | none keeps enough | |")
            continue
        cells = [
            name,
            str(best.min_goal_pixels),
            f"{best.min_goal_share:g}",
            f"{best.true_kept}/{best.true_total}",
            f"{best.false_accepted}/{best.false_total}",
        ]
        if best == chosen:
            cells = [f"**{c}**" for c in cells]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def sweep_table(scores: Sequence[ThresholdScore], chosen: ThresholdScore | None = None) -> str:
    """A Markdown grid at one score threshold (the chosen one's, else the first): one row per
    pixel threshold, one column per share threshold, each cell ``true kept / false accepted``
    (the chosen pair in bold)."""
    if scores:
        at = chosen.score_threshold if chosen is not None else scores[0].score_threshold
        scores = [s for s in scores if s.score_threshold == at]
    shares = sorted({s.min_goal_share for s in scores})
    pixels = sorted({s.min_goal_pixels for s in scores})
    by_pair = {(s.min_goal_pixels, s.min_goal_share): s for s in scores}
    header = ["min goal pixels \\ min share", *(f"{v:g}" for v in shares)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for p in pixels:
        cells = [str(p)]
        for v in shares:
            s = by_pair[(p, v)]
            text = f"{s.true_kept} / {s.false_accepted}"
            cells.append(f"**{text}**" if s == chosen else text)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def evidence_ranges(samples: Sequence[EvidenceSample]) -> dict[str, dict[str, float]]:
    """Min and max goal pixels and share of the true goals and of the false detections."""
    out: dict[str, dict[str, float]] = {}
    for name, want in (("true_goals", True), ("false_detections", False)):
        group = [s for s in samples if s.true_goal is want]
        out[name] = {
            "count": len(group),
            "goal_pixels_min": min((s.goal_pixels for s in group), default=math.nan),
            "goal_pixels_max": max((s.goal_pixels for s in group), default=math.nan),
            "share_min": min((s.share for s in group), default=math.nan),
            "share_max": max((s.share for s in group), default=math.nan),
        }
    return out


# ----------------------------------------------------------------------------- settings grids


@dataclass(frozen=True)
class GridPoint:
    """One setting of a grid evaluation and what its run measured.

    Attributes:
        settings: flag name (without ``--``) -> value, in the grid's order.
        episodes: episodes in the run.
        success: SR.
        spl: SPL.
        false_positive_share: share of episodes that ended in a false-positive STOP.
        mean_steps: mean episode length in steps.
    """

    settings: tuple[tuple[str, str], ...]
    episodes: int
    success: float
    spl: float
    false_positive_share: float
    mean_steps: float

    @property
    def name(self) -> str:
        """``flag=value,flag=value``: the run's folder name."""
        return point_name(self.settings)


def point_name(settings: Sequence[tuple[str, str]]) -> str:
    """The folder name of a grid point: ``flag=value`` joined by commas (``base`` if empty)."""
    return ",".join(f"{k}={v}" for k, v in settings) or "base"


def grid_point(settings: Sequence[tuple[str, str]], summary: Mapping[str, Any]) -> GridPoint:
    """A :class:`GridPoint` from its settings and its run's ``summary.json``."""
    shares = summary["outcomes"]["shares"]
    return GridPoint(
        settings=tuple(settings),
        episodes=int(summary["episodes"]),
        success=float(summary["success"]),
        spl=float(summary["spl"]),
        false_positive_share=float(shares[Outcome.FALSE_POSITIVE_STOP.value]),
        mean_steps=float(summary["steps"]),
    )


def best_point(points: Sequence[GridPoint]) -> GridPoint:
    """The highest SR; ties: the fewest false-positive STOPs, then the shortest episodes."""
    if not points:
        raise TuningInputError("no grid point was evaluated")
    return min(points, key=lambda p: (-p.success, p.false_positive_share, p.mean_steps))


def grid_table(points: Sequence[GridPoint], chosen: GridPoint | None = None) -> str:
    """A Markdown table of the grid's runs (the chosen one in bold)."""
    header = ["setting", "episodes", "SR", "SPL", "false-positive STOPs", "mean steps"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for p in points:
        name = f"**{p.name}**" if p == chosen else p.name
        lines.append(
            f"| {name} | {p.episodes} | {p.success:.3f} | {p.spl:.3f} | "
            f"{p.false_positive_share:.3f} | {p.mean_steps:.1f} |"
        )
    return "\n".join(lines) + "\n"
