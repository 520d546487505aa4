"""The runner writes each episode's outcome class, sums it, and `fsenav report` shows it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fsenav.cli import main
from fsenav.core.observations import CameraConfig
from fsenav.eval.outcomes import Outcome, OutcomeConfig, outcome_counts
from fsenav.eval.report import outcome_table, summarize
from fsenav.eval.runner import EPISODES_FILE, EvalConfig, read_run_outcomes, run_evaluation

DATASET = Path(__file__).resolve().parents[2] / "data" / "objectnav"
STOP_CLASSES = {Outcome.SUCCESS, Outcome.STOP_NEAR_GOAL, Outcome.FALSE_POSITIVE_STOP}


def _check_consistent(record: dict) -> None:
    """The written class agrees with the record's own success, STOP, DTG and steps."""
    outcome = Outcome(record["outcome"])
    facts = record["outcome_facts"]
    assert facts["max_steps"] == 500
    assert 0 <= facts["steps_without_progress"] <= record["steps"]
    if record["success"]:
        assert outcome is Outcome.SUCCESS
    elif record["called_stop"]:
        near = record["distance_to_goal"] <= OutcomeConfig().near_goal_m
        assert outcome is (Outcome.STOP_NEAR_GOAL if near else Outcome.FALSE_POSITIVE_STOP)
    else:
        assert record["steps"] == 500 and outcome not in STOP_CLASSES


def test_an_evaluation_writes_and_sums_each_episodes_outcome(tmp_path: Path) -> None:
    """Two val episodes of the frontier agent (ground truth, 160x120): each line has an outcome
    consistent with its metrics and a seen flag of the map-based agent; summary.json sums the
    classes (counts and shares over both episodes) and results.md tabulates them."""
    config = EvalConfig(
        "frontier",
        "val",
        tmp_path,
        dataset_dir=DATASET,
        episodes=2,
        workers=1,
        seg="gt",
        camera=CameraConfig(width_px=160, height_px=120),
    )
    summary = run_evaluation(config, progress=False)
    records = [json.loads(line) for line in (tmp_path / EPISODES_FILE).read_text().splitlines()]
    assert len(records) == 2
    for record in records:
        _check_consistent(record)
        assert isinstance(record["outcome_facts"]["goal_seen_on_map"], bool)
        if record["outcome"] == Outcome.SUCCESS:
            assert record["outcome_facts"]["goal_seen_on_map"] is True
    counts = summary["outcomes"]["counts"]
    assert counts == outcome_counts(records) and sum(counts.values()) == 2
    assert counts["success"] == round(summary["success"] * 2)
    assert sum(summary["outcomes"]["shares"].values()) == pytest.approx(1.0)
    assert summary["config"]["outcomes"] == {
        "near_goal_m": 1.0,
        "stuck_radius_m": 0.5,
        "stuck_steps": 50,
    }
    assert "## Outcomes" in (tmp_path / "results.md").read_text()
    per_category = summary["outcomes_per_category"]
    assert set(per_category) == {r["object_category"] for r in records}
    summed = {k: sum(c["counts"][k] for c in per_category.values()) for k in counts}
    assert summed == counts
    assert "## Outcomes per category" in (tmp_path / "results.md").read_text()


def test_an_agent_without_a_map_has_no_seen_flag(tmp_path: Path) -> None:
    """A random walk's episode records goal_seen_on_map as null (not applicable), never a
    seen or never-seen timeout."""
    config = EvalConfig("random-walk", "val", tmp_path, dataset_dir=DATASET, episodes=1, workers=1)
    run_evaluation(config, progress=False)
    (record,) = [json.loads(line) for line in (tmp_path / EPISODES_FILE).read_text().splitlines()]
    _check_consistent(record)
    assert record["outcome_facts"]["goal_seen_on_map"] is None
    assert record["outcome"] not in {"timeout_goal_seen", "timeout_goal_never_seen"}


def _old_run(folder: Path) -> None:
    """A run folder as `fsenav eval` wrote it before the taxonomy: no outcome fields."""
    old = [
        {"success": 1.0, "called_stop": True, "distance_to_goal": 0.05},
        {"success": 0.0, "called_stop": True, "distance_to_goal": 7.0},
        {"success": 0.0, "called_stop": False, "distance_to_goal": 3.0},
    ]
    records = [
        {"episode_id": f"ep{i}", "spl": r["success"], "soft_spl": r["success"], **r}
        for i, r in enumerate(old)
    ]
    folder.mkdir()
    (folder / EPISODES_FILE).write_text("".join(json.dumps(r) + "\n" for r in records))
    summary = {**summarize(records), "method": "frontier", "seg": "learned"}
    (folder / "summary.json").write_text(json.dumps(summary))


def test_report_reads_old_runs_and_tabulates_their_outcomes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`fsenav report` on an old run: after the comparison table, one taxonomy row per run
    folder, its success and false positive classified from the old fields and its timeout
    unknown."""
    run = tmp_path / "old"
    _old_run(run)
    assert main(["report", str(run), "--out", str(tmp_path / "t.md")]) == 0
    out = capsys.readouterr().out
    assert out == (tmp_path / "t.md").read_text()
    row = out.splitlines()[-1]
    assert row == (
        f"| {run} | 3 | 1 (33.3%) | 0 (0.0%) | 1 (33.3%) | 0 (0.0%) | 0 (0.0%) | 0 (0.0%) "
        "| 0 (0.0%) | 1 (33.3%) |"
    )
    assert out.splitlines()[-3].startswith("| run | episodes | success | stop_near_goal |")


def test_a_folder_without_episodes_counts_nothing(tmp_path: Path) -> None:
    """No episodes.jsonl: every class 0, and the table row says 0 episodes."""
    counts = read_run_outcomes(tmp_path)
    assert set(counts.values()) == {0}
    row = outcome_table({"empty": counts}).splitlines()[-1]
    assert row == "| empty | 0 | 0 | 0 | 0 | 0 | 0 | 0 | 0 | 0 |"
