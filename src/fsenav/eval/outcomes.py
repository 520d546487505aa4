"""How an ObjectNav episode ended: one failure class per episode, from plain episode facts.

A success rate says how often the agent succeeded; this taxonomy says why it did not. Each
episode gets exactly one :class:`Outcome`, decided by :func:`classify_outcome` from an
:class:`EpisodeFacts` in this order of precedence (the first rule that holds wins):

1. ``success``: Habitat's success (STOP called within the success distance of a goal view
   point; :func:`fsenav.sim.metrics.success`).
2. ``stop_near_goal``: STOP called, not a success, and the geodesic distance to the nearest goal
   view point (DTG) at most :attr:`OutcomeConfig.near_goal_m` (1 m): the agent found a true goal
   but stopped short of a view point.
3. ``goal_on_another_floor``: in a multi-floor house, not a success nor a STOP near the goal,
   and the agent ended on another storey than the goal's (``end_floor != goal_floor``; the
   goal's storey is that of the object nearest the start, :attr:`EpisodeFacts.goal_floor`):
   whatever else went wrong, it did not reach the goal's storey (the paper's second failure
   cause on HM3D, section V.B; a timeout or a false STOP, stuck included).
4. ``false_positive_stop``: STOP called farther than ``near_goal_m`` from every goal: the agent
   stopped at something it took for the goal (with a learned segmenter, mostly a look-alike).
5. ``stuck``: the step limit was reached and the agent had not left a disk of
   :attr:`OutcomeConfig.stuck_radius_m` around its final position for the last
   :attr:`OutcomeConfig.stuck_steps` steps or more (:func:`steps_without_progress`): a motion or
   planning failure, whatever the agent had seen.
6. ``timeout_goal_seen``: the step limit was reached and the goal category had been on the
   agent's map at some step (it headed for it but never called STOP). "On the map" is what the
   agent believed: with a learned segmenter the cells may be a false detection.
7. ``timeout_goal_never_seen``: the step limit was reached and the goal category was never on
   the agent's map: an exploration (or perception) failure.
8. ``timeout_no_map``: the step limit was reached by an agent that keeps no map (random walk),
   for which "seen on the map" does not apply.

``unknown`` is not a rule of :func:`classify_outcome`: it is what :func:`record_outcome` gives a
timed-out episode recorded before these facts were written (an older ``episodes.jsonl``), whose
seen/stuck facts are missing.

``goal_on_another_floor`` needs the episode's floors (the runner writes them for a house of
several storeys); counts and tables list it only where a record names them, so those of
single-floor runs are as before the class existed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray


class Outcome(StrEnum):
    """The failure class of one episode (values as written to ``episodes.jsonl``), in
    precedence order; see the module docstring."""

    SUCCESS = "success"
    STOP_NEAR_GOAL = "stop_near_goal"
    GOAL_ON_ANOTHER_FLOOR = "goal_on_another_floor"
    FALSE_POSITIVE_STOP = "false_positive_stop"
    STUCK = "stuck"
    TIMEOUT_GOAL_SEEN = "timeout_goal_seen"
    TIMEOUT_GOAL_NEVER_SEEN = "timeout_goal_never_seen"
    TIMEOUT_NO_MAP = "timeout_no_map"
    UNKNOWN = "unknown"


@dataclass(frozen=True)
class OutcomeConfig:
    """Thresholds of the taxonomy (saved with every run's summary)."""

    near_goal_m: float = 1.0
    """A STOP that is not a success but within this geodesic distance of a goal view point
    (inclusive) is ``stop_near_goal``, farther is ``false_positive_stop``, metres. Within 1 m
    the agent is beside a true goal (four forward steps), so its STOP found the object and
    missed only the view point; a STOP at a look-alike usually ends metres away."""
    stuck_radius_m: float = 0.5
    """An agent that stays within this distance of its final position makes no progress,
    metres: two forward steps (0.25 m each), so turning in place, bumping into a wall or
    rocking back and forth is no progress, and walking anywhere is."""
    stuck_steps: int = 50
    """A timed-out episode whose last ``stuck_steps`` steps or more made no progress is
    ``stuck``: two global-step intervals (25 steps each), i.e. two goals chosen without the
    agent getting anywhere, and a tenth of the 500-step budget (over four full turns in place)."""

    def __post_init__(self) -> None:
        if not (self.near_goal_m >= 0 and self.stuck_radius_m >= 0 and self.stuck_steps >= 1):
            raise ValueError("need near_goal_m >= 0, stuck_radius_m >= 0 and stuck_steps >= 1")


@dataclass(frozen=True)
class EpisodeFacts:
    """What :func:`classify_outcome` needs to know about one finished episode.

    Attributes:
        called_stop: the episode ended with the agent's STOP (else by the step limit).
        success: Habitat's success (STOP within the success distance of a goal view point).
        distance_to_goal_m: DTG at the end, the geodesic distance to the nearest goal view
            point, metres.
        steps: actions taken.
        max_steps: the step limit of the episode.
        goal_seen_on_map: whether the goal category was on the agent's map at some step of the
            episode (:attr:`fsenav.agent.NavAgent.goal_category_seen`); None for an agent
            without a map.
        steps_without_progress: trailing steps during which the agent stayed within
            :attr:`OutcomeConfig.stuck_radius_m` of its final position
            (:func:`steps_without_progress`).
        goal_floor: in a multi-floor house, the storey of the goal object nearest the start
            (the episode's ``info.goal_floor``); None elsewhere.
        end_floor: in a multi-floor house, the storey the agent ended on (the env's
            ``floor``); None elsewhere.
    """

    called_stop: bool
    success: bool
    distance_to_goal_m: float
    steps: int
    max_steps: int
    goal_seen_on_map: bool | None
    steps_without_progress: int
    goal_floor: int | None = None
    end_floor: int | None = None

    def __post_init__(self) -> None:
        if self.success and not self.called_stop:
            raise ValueError("a success needs STOP")
        if not self.called_stop and self.steps < self.max_steps:
            raise ValueError(
                f"an episode without STOP ends at the step limit, got {self.steps} of "
                f"{self.max_steps} steps"
            )
        if math.isnan(self.distance_to_goal_m) or self.distance_to_goal_m < 0:
            raise ValueError(f"distance_to_goal_m must be >= 0, got {self.distance_to_goal_m}")
        if not 0 <= self.steps_without_progress <= self.steps:
            raise ValueError("steps_without_progress must lie in [0, steps]")
        if (self.goal_floor is None) != (self.end_floor is None):
            raise ValueError("goal_floor and end_floor are given together or not at all")

    @property
    def on_another_floor(self) -> bool:
        """Whether the agent ended on another storey than the goal's (False without floors)."""
        return self.goal_floor is not None and self.goal_floor != self.end_floor


def classify_outcome(facts: EpisodeFacts, config: OutcomeConfig = OutcomeConfig()) -> Outcome:
    """The one :class:`Outcome` of an episode, by the precedence of the module docstring."""
    if facts.success:
        return Outcome.SUCCESS
    if facts.called_stop and facts.distance_to_goal_m <= config.near_goal_m:
        return Outcome.STOP_NEAR_GOAL
    if facts.on_another_floor:
        return Outcome.GOAL_ON_ANOTHER_FLOOR
    if facts.called_stop:
        return Outcome.FALSE_POSITIVE_STOP
    if facts.steps_without_progress >= config.stuck_steps:
        return Outcome.STUCK
    if facts.goal_seen_on_map is None:
        return Outcome.TIMEOUT_NO_MAP
    return Outcome.TIMEOUT_GOAL_SEEN if facts.goal_seen_on_map else Outcome.TIMEOUT_GOAL_NEVER_SEEN


def steps_without_progress(
    positions_xyz: Sequence[Sequence[float]] | NDArray[np.floating], radius_m: float
) -> int:
    """Trailing steps that began and ended within ``radius_m`` of the final position.

    With ``p_0`` the start and ``p_T`` the position after the last of ``T`` steps, this is
    ``T - t* - 1`` for the last ``t*`` with ``|p_t* - p_T| > radius_m`` (Euclidean, metres;
    exactly ``radius_m`` is within), or ``T`` when the agent never was farther than
    ``radius_m`` from where it ended. The step that entered the disk made progress and is not
    counted: a last step of more than ``radius_m`` gives 0.

    Args:
        positions_xyz: (T + 1, 3) world positions, the start first, one per step after it.
        radius_m: the no-progress radius (:attr:`OutcomeConfig.stuck_radius_m`).

    Returns:
        An integer in ``[0, T]``.
    """
    pts = np.asarray(positions_xyz, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        raise ValueError("need at least the start position")
    away = np.flatnonzero(np.linalg.norm(pts - pts[-1], axis=1) > radius_m)
    last_step = len(pts) - 1
    return last_step if len(away) == 0 else last_step - int(away[-1]) - 1


# ----------------------------------------------------------------------------- records

FACTS_KEY = "outcome_facts"
"""The key of an ``episodes.jsonl`` record holding the facts that are not metrics already
(``max_steps``, ``goal_seen_on_map``, ``steps_without_progress``); ``called_stop``, ``success``,
``distance_to_goal`` and ``steps`` are the record's own fields."""

OUTCOME_KEY = "outcome"
"""The key of an ``episodes.jsonl`` record holding its :class:`Outcome` value."""


def record_fields(facts: EpisodeFacts, config: OutcomeConfig = OutcomeConfig()) -> dict[str, Any]:
    """The fields the runner adds to an episode's record: its outcome and the new facts
    (the floors only where the episode has them)."""
    new: dict[str, Any] = {
        "max_steps": facts.max_steps,
        "goal_seen_on_map": facts.goal_seen_on_map,
        "steps_without_progress": facts.steps_without_progress,
    }
    if facts.goal_floor is not None:
        new |= {"goal_floor": facts.goal_floor, "end_floor": facts.end_floor}
    return {OUTCOME_KEY: classify_outcome(facts, config).value, FACTS_KEY: new}


def record_outcome(record: Mapping[str, Any]) -> Outcome:
    """The :class:`Outcome` of one ``episodes.jsonl`` record, also of one written before the
    taxonomy existed.

    A record with an ``outcome`` keeps it (it was classified with its run's thresholds). An
    older one is classified from the fields it has: success, and STOP near or far by the
    default :attr:`OutcomeConfig.near_goal_m`; a timeout lacks the seen and stuck facts and is
    ``unknown``, as is a record without ``called_stop`` or ``success``.
    """
    if OUTCOME_KEY in record:
        return Outcome(record[OUTCOME_KEY])
    if "success" not in record or "called_stop" not in record:
        return Outcome.UNKNOWN
    if float(record["success"]) > 0:
        return Outcome.SUCCESS
    if not record["called_stop"] or "distance_to_goal" not in record:
        return Outcome.UNKNOWN
    near = float(record["distance_to_goal"]) <= OutcomeConfig().near_goal_m
    return Outcome.STOP_NEAR_GOAL if near else Outcome.FALSE_POSITIVE_STOP


def outcome_counts(records: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """Episodes per :class:`Outcome`, in precedence order: every class, but
    ``goal_on_another_floor`` only where a record names its floors (or has that outcome)."""
    outcomes = [record_outcome(record) for record in records]
    floors = Outcome.GOAL_ON_ANOTHER_FLOOR in outcomes or any(
        "goal_floor" in record.get(FACTS_KEY, {}) for record in records
    )
    counts = {o.value: 0 for o in Outcome if floors or o is not Outcome.GOAL_ON_ANOTHER_FLOOR}
    for outcome in outcomes:
        counts[outcome.value] += 1
    return counts


def outcome_summary(records: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """``{"counts": {class: n}, "shares": {class: n / episodes}}`` (shares 0 without episodes)."""
    counts = outcome_counts(records)
    total = len(records)
    shares = {name: n / total if total else 0.0 for name, n in counts.items()}
    return {"counts": counts, "shares": shares}


def verification_summary(records: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """What the verification phases of a run did, summed over its episodes.

    ``phases`` (verifications started), ``confirmed``, ``rejected``, ``episodes_with_rejection``,
    ``phase_steps`` (actions the phases took, their STOPs included) and ``phase_step_share``
    (those over all steps of the run); None for a run without verification (no ``verdicts``).
    """
    with_verdicts = [r for r in records if "verdicts" in r]
    if not with_verdicts:
        return None
    verdicts = [v for r in with_verdicts for v in r["verdicts"]]
    confirmed = sum(1 for v in verdicts if v["confirmed"])
    phase_steps = sum(int(v["steps"]) for v in verdicts)
    total_steps = sum(int(r["steps"]) for r in records)
    return {
        "phases": len(verdicts),
        "confirmed": confirmed,
        "rejected": len(verdicts) - confirmed,
        "episodes_with_rejection": sum(
            1 for r in with_verdicts if any(not v["confirmed"] for v in r["verdicts"])
        ),
        "phase_steps": phase_steps,
        "phase_step_share": phase_steps / total_steps if total_steps else 0.0,
    }
