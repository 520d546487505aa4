"""The failure taxonomy: one class per hand-made episode, its boundaries and its precedence."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from fsenav.eval.outcomes import (
    EpisodeFacts,
    Outcome,
    OutcomeConfig,
    classify_outcome,
    outcome_counts,
    outcome_summary,
    record_fields,
    record_outcome,
    steps_without_progress,
    verification_summary,
)
from fsenav.eval.report import verification_table

STOPPED = EpisodeFacts(
    called_stop=True,
    success=False,
    distance_to_goal_m=9.5,
    steps=180,
    max_steps=500,
    goal_seen_on_map=True,
    steps_without_progress=3,
)
"""A STOP 9.5 m from any goal after 180 of 500 steps, the agent moving until it stopped."""

TIMED_OUT = EpisodeFacts(
    called_stop=False,
    success=False,
    distance_to_goal_m=4.0,
    steps=500,
    max_steps=500,
    goal_seen_on_map=False,
    steps_without_progress=10,
)
"""The step limit reached 4 m from the goal, the agent still moving (10 steps in place)."""


def test_success() -> None:
    """STOP 0.05 m from a view point is a success, however long the agent stood before."""
    facts = replace(STOPPED, success=True, distance_to_goal_m=0.05, steps_without_progress=180)
    assert classify_outcome(facts) is Outcome.SUCCESS


def test_stop_within_one_metre_of_a_goal_is_a_near_miss() -> None:
    """STOP 0.6 m from a goal view point, not a success: stop_near_goal."""
    assert classify_outcome(replace(STOPPED, distance_to_goal_m=0.6)) is Outcome.STOP_NEAR_GOAL


def test_stop_exactly_one_metre_from_a_goal_is_still_near() -> None:
    """The 1 m radius is inclusive; the next float beyond it is a false positive."""
    at = replace(STOPPED, distance_to_goal_m=1.0)
    beyond = replace(STOPPED, distance_to_goal_m=math.nextafter(1.0, 2.0))
    assert classify_outcome(at) is Outcome.STOP_NEAR_GOAL
    assert classify_outcome(beyond) is Outcome.FALSE_POSITIVE_STOP


def test_stop_far_from_every_goal_is_a_false_positive() -> None:
    """STOP 9.5 m from the nearest goal: false_positive_stop, whether or not it saw the goal."""
    assert classify_outcome(STOPPED) is Outcome.FALSE_POSITIVE_STOP
    assert classify_outcome(replace(STOPPED, goal_seen_on_map=None)) is (
        Outcome.FALSE_POSITIVE_STOP
    )


def test_a_stop_after_standing_still_is_judged_by_its_distance_not_as_stuck() -> None:
    """STOP precedes stuck: 180 steps in place then STOP 9.5 m away is a false positive."""
    facts = replace(STOPPED, steps_without_progress=180)
    assert classify_outcome(facts) is Outcome.FALSE_POSITIVE_STOP


def test_timeout_having_seen_the_goal() -> None:
    """The step limit reached, the goal category on the map at some step: timeout_goal_seen."""
    facts = replace(TIMED_OUT, goal_seen_on_map=True)
    assert classify_outcome(facts) is Outcome.TIMEOUT_GOAL_SEEN


def test_timeout_never_having_seen_the_goal() -> None:
    """The step limit reached, the goal category never on the map: timeout_goal_never_seen."""
    assert classify_outcome(TIMED_OUT) is Outcome.TIMEOUT_GOAL_NEVER_SEEN


def test_timeout_of_an_agent_without_a_map() -> None:
    """A random walk has no map, so the seen/never-seen split does not apply: timeout_no_map."""
    facts = replace(TIMED_OUT, goal_seen_on_map=None)
    assert classify_outcome(facts) is Outcome.TIMEOUT_NO_MAP


TIMEOUT_BY_SEEN = {
    True: Outcome.TIMEOUT_GOAL_SEEN,
    False: Outcome.TIMEOUT_GOAL_NEVER_SEEN,
    None: Outcome.TIMEOUT_NO_MAP,
}
"""The class of a timeout that is not stuck, by its ``goal_seen_on_map`` fact."""


@pytest.mark.parametrize("seen", [True, False, None])
def test_exactly_n_steps_without_progress_is_stuck_and_one_fewer_is_not(
    seen: bool | None,
) -> None:
    """Stuck from 50 trailing steps in place (the default N) on, before any seen/unseen split;
    49 steps fall to the seen, never-seen or no-map timeout."""
    n = OutcomeConfig().stuck_steps
    assert n == 50
    stuck = replace(TIMED_OUT, goal_seen_on_map=seen, steps_without_progress=n)
    assert classify_outcome(stuck) is Outcome.STUCK
    moving = replace(stuck, steps_without_progress=n - 1)
    assert classify_outcome(moving) is TIMEOUT_BY_SEEN[seen]


def test_thresholds_come_from_the_config() -> None:
    """With N = 10 and a 3 m near radius, 10 steps in place are stuck, a STOP 2.5 m away near."""
    config = OutcomeConfig(near_goal_m=3.0, stuck_steps=10)
    assert classify_outcome(TIMED_OUT, config) is Outcome.STUCK
    near = replace(STOPPED, distance_to_goal_m=2.5)
    assert classify_outcome(near, config) is Outcome.STOP_NEAR_GOAL


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"success": True, "called_stop": False}, "success needs STOP"),
        ({"called_stop": False, "steps": 499}, "ends at the step limit"),
        ({"distance_to_goal_m": -0.1}, "distance_to_goal_m"),
        ({"distance_to_goal_m": math.nan}, "distance_to_goal_m"),
        ({"steps_without_progress": 181}, "steps_without_progress"),
    ],
)
def test_impossible_episodes_are_refused(changes: dict[str, object], message: str) -> None:
    """Facts no episode can have (a success without STOP, an early end without STOP, a negative
    distance, more steps in place than steps) raise rather than get a class."""
    with pytest.raises(ValueError, match=message):
        replace(STOPPED, **changes)


def test_bad_thresholds_are_refused() -> None:
    """A zero N would make every timeout stuck."""
    with pytest.raises(ValueError):
        OutcomeConfig(stuck_steps=0)


# ----------------------------------------------------------------------------- progress


def _along_x(*xs: float) -> list[list[float]]:
    return [[x, 0.0, 0.0] for x in xs]


def test_steps_in_place_after_walking() -> None:
    """Walking 0.25 m steps to x = 1 then standing 2 steps: positions from x = 0.5 (exactly the
    0.5 m radius, within) on are in the disk, so the 4 steps after it count."""
    path = _along_x(0.0, 0.25, 0.5, 0.75, 1.0, 1.0, 1.0)
    assert steps_without_progress(path, 0.5) == 4


def test_never_moving_counts_every_step() -> None:
    """Turning in place for 12 steps: 12 steps without progress; no step at all: 0."""
    assert steps_without_progress(_along_x(*[2.0] * 13), 0.5) == 12
    assert steps_without_progress(_along_x(2.0), 0.5) == 0


def test_a_last_step_out_of_the_disk_is_progress() -> None:
    """Standing still, then one step of 1 m: the step that left made progress, 0 counted."""
    assert steps_without_progress(_along_x(0.0, 0.0, 0.0, 1.0), 0.5) == 0


def test_rocking_back_and_forth_inside_the_disk_is_no_progress() -> None:
    """Forward and back by 0.25 m for 6 steps after arriving: 6 steps (y and z count too)."""
    path = [[0.0, 0.0, -3.0], [0.0, 0.0, 0.0], *([[0.25, 0.0, 0.0], [0.0, 0.0, 0.0]] * 3)]
    assert steps_without_progress(path, 0.5) == 6


# ----------------------------------------------------------------------------- records


def _old(called_stop: bool, success: float, dtg: float) -> dict[str, object]:
    """A record as episodes.jsonl held it before the taxonomy (no outcome, no facts)."""
    return {
        "episode_id": "ep",
        "success": success,
        "distance_to_goal": dtg,
        "called_stop": called_stop,
        "steps": 500 if not called_stop else 120,
    }


def test_record_fields_carry_the_outcome_and_its_facts() -> None:
    """The runner's added fields: the class value and the facts not already in the record."""
    assert record_fields(STOPPED) == {
        "outcome": "false_positive_stop",
        "outcome_facts": {"max_steps": 500, "goal_seen_on_map": True, "steps_without_progress": 3},
    }


def test_a_record_with_an_outcome_keeps_it() -> None:
    """A stored class is what its run decided (its own thresholds), not reclassified."""
    record = {**_old(False, 0.0, 4.0), **record_fields(TIMED_OUT, OutcomeConfig(stuck_steps=10))}
    assert record_outcome(record) is Outcome.STUCK


def test_old_records_are_classified_from_the_fields_they_have() -> None:
    """Success, a STOP 1 m (near) or 1.5 m (false positive) away, from the old fields; a
    timeout lacks the seen and stuck facts and is unknown, as is a record without STOP."""
    assert record_outcome(_old(True, 1.0, 0.05)) is Outcome.SUCCESS
    assert record_outcome(_old(True, 0.0, 1.0)) is Outcome.STOP_NEAR_GOAL
    assert record_outcome(_old(True, 0.0, 1.5)) is Outcome.FALSE_POSITIVE_STOP
    assert record_outcome(_old(False, 0.0, 4.0)) is Outcome.UNKNOWN
    assert record_outcome({"episode_id": "ep", "success": 0.0}) is Outcome.UNKNOWN


def test_counts_and_shares() -> None:
    """Four episodes: one success, one false positive, two old timeouts (unknown); every class
    is listed, in precedence order (goal_on_another_floor only for records with floors), and
    the shares sum to one."""
    records = [
        _old(True, 1.0, 0.0),
        {**_old(True, 0.0, 9.5), **record_fields(STOPPED)},
        _old(False, 0.0, 4.0),
        _old(False, 0.0, 3.0),
    ]
    counts = outcome_counts(records)
    assert list(counts) == [o.value for o in Outcome if o is not Outcome.GOAL_ON_ANOTHER_FLOOR]
    assert counts == {
        "success": 1,
        "stop_near_goal": 0,
        "false_positive_stop": 1,
        "stuck": 0,
        "timeout_goal_seen": 0,
        "timeout_goal_never_seen": 0,
        "timeout_no_map": 0,
        "unknown": 2,
    }
    shares = outcome_summary(records)["shares"]
    assert shares["unknown"] == 0.5 and shares["success"] == 0.25
    assert sum(shares.values()) == 1.0
    assert outcome_summary([])["shares"]["success"] == 0.0


def test_verification_sums_count_phases_rejections_and_their_steps() -> None:
    """Two verified episodes (one rejection then a confirmation; one confirmation) and one
    that never verified: 3 phases, 2 confirmed, 1 rejected in 1 episode, 4 + 3 + 2 phase steps
    of 300 steps in all; a run without verdicts has no sums."""
    verdict = {"component_pixels": 9, "goal_pixels": 9, "views": 2}
    records = [
        {"steps": 120, "verdicts": [verdict | {"confirmed": False, "steps": 4},
                                    verdict | {"confirmed": True, "steps": 3}]},
        {"steps": 80, "verdicts": [verdict | {"confirmed": True, "steps": 2}]},
        {"steps": 100, "verdicts": []},
    ]  # fmt: skip
    assert verification_summary(records) == {
        "phases": 3,
        "confirmed": 2,
        "rejected": 1,
        "episodes_with_rejection": 1,
        "phase_steps": 9,
        "phase_step_share": 9 / 300,
    }
    assert verification_summary([{"steps": 10}]) is None
    table = verification_table({"a": {"verification": verification_summary(records)}, "b": {}})
    assert "| a | 3 | 2 | 1 | 1 | 9 (3.0%) |" in table and "| b | off |" in table
