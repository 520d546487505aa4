"""Multi-floor episodes: the taxonomy's goal_on_another_floor class and SR / SPL of same- and
cross-floor episodes apart (summary.json, results.md, `fsenav report`), on hand-made records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fsenav.cli import main
from fsenav.core.observations import CameraConfig
from fsenav.eval.outcomes import (
    EpisodeFacts,
    Outcome,
    classify_outcome,
    outcome_counts,
    record_fields,
)
from fsenav.eval.report import floor_table, summarize_by_floor
from fsenav.eval.runner import EPISODES_FILE, EvalConfig, run_evaluation, write_summary


def _facts(
    stop: bool, success: bool, dtg_m: float, goal: int | None, end: int | None, stuck: int = 0
) -> EpisodeFacts:
    return EpisodeFacts(
        called_stop=stop,
        success=success,
        distance_to_goal_m=dtg_m,
        steps=120 if stop else 500,
        max_steps=500,
        goal_seen_on_map=False,
        steps_without_progress=stuck,
        goal_floor=goal,
        end_floor=end,
    )


@pytest.mark.parametrize(
    ("facts", "expected"),
    [
        (_facts(False, False, 9.0, 1, 0), Outcome.GOAL_ON_ANOTHER_FLOOR),  # timed out below
        (_facts(False, False, 9.0, 1, 0, stuck=80), Outcome.GOAL_ON_ANOTHER_FLOOR),  # stuck
        (_facts(True, False, 6.0, 0, 1), Outcome.GOAL_ON_ANOTHER_FLOOR),  # false STOP above
        (_facts(True, False, 6.0, 1, 1), Outcome.FALSE_POSITIVE_STOP),  # on the goal's storey
        (_facts(False, False, 9.0, 1, 1), Outcome.TIMEOUT_GOAL_NEVER_SEEN),
        (_facts(True, False, 0.6, 1, 0), Outcome.STOP_NEAR_GOAL),  # near it, say on the stairs
        (_facts(True, True, 0.05, 1, 1), Outcome.SUCCESS),
        (_facts(False, False, 9.0, None, None), Outcome.TIMEOUT_GOAL_NEVER_SEEN),  # one floor
    ],
)
def test_goal_on_another_floor_precedes_false_stops_and_timeouts(
    facts: EpisodeFacts, expected: Outcome
) -> None:
    """A failure that ended on another storey than the goal's is goal_on_another_floor,
    whether it timed out, got stuck or stopped at a wrong object; a STOP near the goal and a
    success keep their classes, and without floors nothing changes."""
    assert classify_outcome(facts) is expected


def test_floors_must_be_given_together() -> None:
    with pytest.raises(ValueError, match="together"):
        _facts(False, False, 9.0, 1, None)


def _record(episode: str, success: float, spl: float, cross: bool, facts: EpisodeFacts) -> dict:
    start = 0
    return {
        "episode_id": episode,
        "scene_id": "house_0.glb",
        "object_category": "bed",
        "geodesic_distance": 8.0,
        "success": success,
        "spl": spl,
        "soft_spl": spl,
        "distance_to_goal": facts.distance_to_goal_m,
        "success_no_stop": success,
        "called_stop": facts.called_stop,
        "steps": facts.steps,
        "path_length_m": 10.0,
        "collisions": 0,
        "seconds": 1.0,
        **record_fields(facts),
        "floors_walked": [start] if facts.end_floor == start else [start, facts.end_floor],
        "end_floor": facts.end_floor,
        "start_floor": start,
        "goal_floor": facts.goal_floor,
        "cross_floor": cross,
    }


RECORDS = [
    _record("e0", 1.0, 0.8, False, _facts(True, True, 0.05, 0, 0)),
    _record("e1", 0.0, 0.0, False, _facts(False, False, 7.0, 0, 0)),
    _record("e2", 1.0, 0.4, False, _facts(True, True, 0.05, 0, 0)),
    _record("e3", 1.0, 0.5, True, _facts(True, True, 0.05, 1, 1)),
    _record("e4", 0.0, 0.0, True, _facts(False, False, 9.0, 1, 0)),
]
"""Three same-floor episodes (two successes, SPL 0.8 and 0.4) and two cross-floor ones (one
success with SPL 0.5, one timeout on the ground floor: goal_on_another_floor)."""


def test_same_and_cross_floor_episodes_are_summarised_apart() -> None:
    """SR 2/3 and SPL 0.4 over the same-floor episodes, SR 1/2 and SPL 0.25 over the
    cross-floor ones; a run whose records do not say cross_floor has no split."""
    by_floor = summarize_by_floor(RECORDS)
    assert by_floor is not None and list(by_floor) == ["same_floor", "cross_floor"]
    same, cross = by_floor["same_floor"], by_floor["cross_floor"]
    assert (same["episodes"], cross["episodes"]) == (3, 2)
    assert same["success"] == pytest.approx(2 / 3) and same["spl"] == pytest.approx(0.4)
    assert cross["success"] == pytest.approx(0.5) and cross["spl"] == pytest.approx(0.25)
    assert "goal_floor" not in same and "cross_floor" in same
    single = [{k: v for k, v in r.items() if "floor" not in k} for r in RECORDS]
    assert summarize_by_floor(single) is None
    assert summarize_by_floor(RECORDS[:3]) is not None
    assert list(summarize_by_floor(RECORDS[:3]) or {}) == ["same_floor"]


def test_goal_on_another_floor_is_counted_only_where_records_name_floors() -> None:
    """The five records count one goal_on_another_floor (after stop_near_goal); the same
    outcomes without floors list the classes of a single-floor run, as before the class."""
    counts = outcome_counts(RECORDS)
    assert list(counts)[:4] == [
        "success",
        "stop_near_goal",
        "goal_on_another_floor",
        "false_positive_stop",
    ]
    assert counts["success"] == 3 and counts["goal_on_another_floor"] == 1
    assert counts["timeout_goal_never_seen"] == 1
    single = [{**r, "outcome_facts": {"max_steps": 500}} for r in RECORDS[:3]]
    assert "goal_on_another_floor" not in outcome_counts(single)


def test_summary_results_and_report_split_the_floors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """write_summary puts by_floor in summary.json and a same-/cross-floor table in
    results.md; `fsenav report` shows one row per run and group, and the outcome table's
    goal_on_another_floor column."""
    run = tmp_path / "run"
    run.mkdir()
    (run / EPISODES_FILE).write_text("".join(json.dumps(r) + "\n" for r in RECORDS))
    config = EvalConfig("fse", "val", run, seg="gt", elevation=True)
    summary = write_summary(config, "val", RECORDS, 1.0)
    saved = json.loads((run / "summary.json").read_text())
    assert saved["by_floor"]["cross_floor"]["success"] == pytest.approx(0.5)
    assert summary["by_floor"]["same_floor"]["episodes"] == 3
    text = (run / "results.md").read_text()
    assert "## Same- and cross-floor episodes" in text
    assert "| fse (cross-floor) | 2 | 0.500 [" in text
    table = floor_table({"r": saved})
    assert [line.split(" | ")[0] for line in table.splitlines()[2:]] == [
        "| r (same-floor)",
        "| r (cross-floor)",
    ]
    assert floor_table({"r": {"episodes": 3}}) == ""
    assert main(["report", str(run)]) == 0
    out = capsys.readouterr().out
    assert f"| {run} (same-floor) | 3 | 0.667 [" in out
    assert f"| {run} (cross-floor) | 2 | 0.500 [" in out
    header = next(
        line for line in out.splitlines() if line.startswith("| run | episodes | success")
    )
    assert "| goal_on_another_floor |" in header
    row = out.splitlines()[-1]
    assert row.startswith(f"| {run} | 5 | 3 (60.0%) | 0 (0.0%) | 1 (20.0%) |")


def test_a_two_storey_evaluation_records_the_floors(tmp_path: Path) -> None:
    """The first episode of the committed two-storey val split (a bed upstairs, start on the
    ground floor) with the frontier agent at 160x120: its record carries the episode's
    floors and the storeys walked, consistent with its outcome, and summary.json splits it
    into the cross-floor group."""
    config = EvalConfig(
        "frontier",
        "val",
        tmp_path,
        dataset_dir=Path(__file__).resolve().parents[2] / "data" / "objectnav-homes-2floors",
        episodes=1,
        workers=1,
        seg="gt",
        camera=CameraConfig(width_px=160, height_px=120),
        elevation=True,
    )
    summary = run_evaluation(config, progress=False)
    (record,) = [json.loads(line) for line in (tmp_path / EPISODES_FILE).read_text().splitlines()]
    assert (record["start_floor"], record["goal_floor"], record["cross_floor"]) == (0, 1, True)
    assert record["floors_walked"][0] == 0 and record["end_floor"] in (0, 1)
    facts = record["outcome_facts"]
    assert (facts["goal_floor"], facts["end_floor"]) == (1, record["end_floor"])
    if record["success"]:
        assert record["outcome"] == "success" and record["end_floor"] == 1
    elif record["end_floor"] == 0:
        assert record["outcome"] == "goal_on_another_floor"
    else:
        assert record["outcome"] not in ("success", "goal_on_another_floor")
    assert list(summary["by_floor"]) == ["cross_floor"]
    assert summary["by_floor"]["cross_floor"]["episodes"] == 1
