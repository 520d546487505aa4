"""Choosing verification thresholds from recorded evidence, and grids of agent settings."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from fsenav.cli import main
from fsenav.eval.tuning import (
    GridPoint,
    TuningInputError,
    best_per_score,
    best_point,
    check_recording_config,
    choose,
    grid_point,
    labelled_evidence,
    point_name,
    recorded_score,
    score_table,
    sweep,
    sweep_table,
)

DATASET = Path(__file__).resolve().parents[2] / "data" / "objectnav"


def _record(
    episode: str, outcome: str, verdicts: list[tuple[bool, int, int]], stop: bool = True
) -> dict[str, Any]:
    return {
        "episode_id": episode,
        "called_stop": stop,
        "success": 1.0 if outcome == "success" else 0.0,
        "outcome": outcome,
        "verdicts": [
            {"confirmed": c, "component_pixels": n, "goal_pixels": g, "views": 2, "steps": 2}
            for c, n, g in verdicts
        ],
    }


RECORDS = [
    _record("a", "success", [(True, 2000, 1500)]),  # share 0.75
    _record("b", "stop_near_goal", [(True, 10000, 700)]),  # share 0.07
    _record("c", "false_positive_stop", [(True, 5000, 150)]),  # share 0.03
    _record("d", "false_positive_stop", [(True, 4000, 20)]),  # share 0.005
    _record("e", "success", [(False, 0, 0), (True, 900, 850)]),  # one unlabelled rejection
    _record("f", "timeout_goal_never_seen", [], stop=False),
]


def test_each_stop_verdict_is_labelled_by_its_episodes_outcome() -> None:
    """Success and STOP near a goal label the last confirmed verdict true, a false-positive
    STOP labels it false; a rejected verdict is unlabelled, an episode without one adds none."""
    evidence = labelled_evidence(RECORDS)
    assert evidence.episodes == 6 and evidence.unlabelled == 1
    got = [(s.episode_id, s.goal_pixels, s.true_goal) for s in evidence.samples]
    assert got == [
        ("a", 1500, True),
        ("b", 700, True),
        ("c", 150, False),
        ("d", 20, False),
        ("e", 850, True),
    ]
    assert evidence.samples[1].share == pytest.approx(0.07)


def test_the_sweep_counts_what_each_pair_confirms() -> None:
    """At (0, 0) every sample passes; at 200 pixels both false detections fail and the true
    ones pass; at share 0.1 the 0.07-share true goal fails too."""
    samples = labelled_evidence(RECORDS).samples
    scores = {(s.min_goal_pixels, s.min_goal_share): s for s in sweep(samples, [0, 200], [0, 0.1])}
    assert (scores[0, 0].true_kept, scores[0, 0].false_accepted) == (3, 2)
    assert (scores[200, 0].true_kept, scores[200, 0].false_accepted) == (3, 0)
    assert (scores[0, 0.1].true_kept, scores[0, 0.1].false_accepted) == (2, 0)
    assert (scores[200, 0.1].true_kept, scores[200, 0.1].false_accepted) == (2, 0)
    assert scores[0, 0].true_total == 3 and scores[0, 0].false_total == 2


def test_the_choice_keeps_the_true_goals_and_sits_inside_the_band() -> None:
    """At share 0 the pixel thresholds 200-600 keep 3 true and accept 0 false (true minimum
    700, false maximum 150), and at share 0.05 also 0 and 100 do (false shares <= 0.03, true
    >= 0.07): of the band's pixel values 0, 100, 200, 300, 400, 600 the lower median, 200, is
    chosen, at the lower median of its equally good shares (0 and 0.05 -> 0). Asking to keep
    every true goal at a share above all of them is refused."""
    samples = labelled_evidence(RECORDS).samples
    scores = sweep(samples, [0, 100, 200, 300, 400, 600, 800], [0.0, 0.05, 0.1])
    chosen = choose(scores, min_true_kept=1.0)
    assert (chosen.min_goal_pixels, chosen.min_goal_share) == (200, 0.0)
    assert (chosen.true_kept, chosen.false_accepted) == (3, 0)
    with pytest.raises(TuningInputError, match="keeps 100%"):
        choose(sweep(samples, [0], [0.9]), min_true_kept=1.0)
    # Keeping only two thirds allows a pair that loses the 0.07-share goal; none accepts fewer
    # false detections than 0, so the most true goals kept still decides.
    assert choose(scores, min_true_kept=0.6).true_kept == 3
    table = sweep_table(scores, chosen)
    assert "| 200 | **3 / 0** |" in table and "| 0 | 3 / 2 |" in table


def test_only_a_recording_run_can_be_tuned_on() -> None:
    """A run whose thresholds could reject would hide what rejected components look like."""
    check_recording_config({"enabled": True, "min_goal_pixels": 0, "min_goal_share": 0.0}, "r")
    for bad in (
        {"enabled": False, "min_goal_pixels": 0, "min_goal_share": 0.0},
        {"enabled": True, "min_goal_pixels": 400, "min_goal_share": 0.0},
        {"enabled": True, "min_goal_pixels": 0, "min_goal_share": 0.03},
    ):
        with pytest.raises(TuningInputError, match="r: not a recording run"):
            check_recording_config(bad, "r")


def test_the_best_grid_point_has_the_highest_sr_then_fewest_false_stops() -> None:
    summary = {"episodes": 10, "success": 0.6, "spl": 0.3, "steps": 210.0}
    outcomes = {"shares": {"false_positive_stop": 0.2}}
    a = grid_point([("target-min-cells", "2")], summary | {"outcomes": outcomes})
    b = GridPoint((("target-min-cells", "4"),), 10, 0.6, 0.3, 0.1, 250.0)
    c = GridPoint((("target-min-cells", "8"),), 10, 0.5, 0.3, 0.0, 150.0)
    assert a.name == "target-min-cells=2" and a.false_positive_share == 0.2
    assert best_point([a, b, c]) is b
    assert point_name([]) == "base"


def test_tune_verify_cli_reads_recording_runs_and_refuses_others(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "rec"
    run.mkdir()
    verify = {"enabled": True, "min_goal_pixels": 0, "min_goal_share": 0.0}
    (run / "summary.json").write_text(json.dumps({"config": {"agent": {"verify": verify}}}))
    (run / "episodes.jsonl").write_text("\n".join(json.dumps(r) for r in RECORDS) + "\n")
    assert main(["tune", "verify", str(run), "--min-true-kept", "1", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["samples"] == 5 and figures["unlabelled_rejections"] == 1
    assert figures["chosen"]["false_accepted"] == 0 and figures["chosen"]["true_kept"] == 3
    assert figures["ranges"]["false_detections"]["goal_pixels_max"] == 150
    verify["min_goal_pixels"] = 400
    (run / "summary.json").write_text(json.dumps({"config": {"agent": {"verify": verify}}}))
    assert main(["tune", "verify", str(run)]) != 0
    assert "not a recording run" in capsys.readouterr().err
    assert main(["tune", "verify", str(tmp_path / "missing")]) != 0
    assert "no summary" in capsys.readouterr().err


def test_tune_grid_runs_one_evaluation_per_point_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Two points of one val episode (ground truth): each its own eval folder with the point's
    setting in its summary; a second call finds both done; a bad axis is refused."""
    args = [
        "tune", "grid", "--method", "frontier", "--split", "val", "--dataset-dir", str(DATASET),
        "--episodes", "1", "--workers", "1", "--seg", "gt",
        "--set", "target-min-cells=2,6", "--out", str(tmp_path), "--json",
    ]  # fmt: skip
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert [p["settings"] for p in out["points"]] == [
        [["target-min-cells", "2"]],
        [["target-min-cells", "6"]],
    ]
    for cells in (2, 6):
        summary = json.loads((tmp_path / f"target-min-cells={cells}" / "summary.json").read_text())
        assert summary["config"]["agent"]["target_min_cells"] == cells
        assert summary["episodes"] == 1
    assert main(args) == 0  # resumed: nothing left to run
    assert json.loads(capsys.readouterr().out.splitlines()[-1]) == out
    assert main([*args[:-5], "--set", "seg=gt", "--out", str(tmp_path), "--json"]) != 0
    assert "expected FLAG=V1,V2 with FLAG one of" in capsys.readouterr().err


def test_tune_grid_sweeps_the_storey_rule_with_the_elevation_observation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--elevation`` reaches every point's run and ``new-storey-after-steps`` is an axis: the
    point's run records the elevation and its floors setting."""
    args = [
        "tune", "grid", "--method", "frontier", "--split", "val", "--dataset-dir", str(DATASET),
        "--episodes", "1", "--workers", "1", "--seg", "gt", "--elevation",
        "--set", "new-storey-after-steps=40", "--out", str(tmp_path), "--json",
    ]  # fmt: skip
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert out["best"] == "new-storey-after-steps=40"
    summary = json.loads((tmp_path / out["best"] / "summary.json").read_text())
    assert summary["config"]["elevation"] is True
    assert summary["config"]["agent"]["floors"]["new_storey_after_steps"] == 40
    assert main([*args[:-5], "--set", "new-storey-after-steps=-3", "--out", str(tmp_path)]) != 0
    assert "bad value '-3'" in capsys.readouterr().err


def _laddered(episode: str, outcome: str, component: int, ladder: dict[str, int]) -> dict[str, Any]:
    record = _record(episode, outcome, [(True, component, ladder["0.8"])])
    record["verdicts"][0]["goal_pixels_by_score"] = ladder
    return record


LADDERED = [
    # true goals: most of their pixels stay goal at high scores
    _laddered("t1", "success", 3000, {"0.8": 2000, "0.9": 1800, "0.95": 1600}),
    _laddered("t2", "success", 2500, {"0.8": 900, "0.9": 800, "0.95": 700}),
    # a look-alike seen as the goal by many pixels at 0.8, few above 0.9
    _laddered("f1", "false_positive_stop", 2000, {"0.8": 1500, "0.9": 300, "0.95": 40}),
]


def test_the_score_axis_separates_a_confident_look_alike() -> None:
    """At the recording's score (0.8) no pixel or share threshold rejects the look-alike
    without losing a true goal (1500 goal pixels, share 0.75, against 900 and 0.36); counted
    at 0.95 it keeps 40 pixels against the true goals' 700-1600, so the chosen triple counts
    at a stricter score. A score no verdict recorded is refused."""
    samples = labelled_evidence(LADDERED, score=0.8).samples
    assert samples[0].goal_pixels_by_score == {0.8: 2000, 0.9: 1800, 0.95: 1600}
    at_08 = choose(sweep(samples, [0, 100, 500, 1000], [0.0], [0.8]), min_true_kept=1.0)
    assert (at_08.true_kept, at_08.false_accepted) == (2, 1)
    scores = sweep(samples, [0, 100, 500, 1000], [0.0], [0.8, 0.9, 0.95])
    chosen = choose(scores, min_true_kept=1.0)
    assert (chosen.true_kept, chosen.false_accepted) == (2, 0)
    # 0.9 separates at 500 pixels, 0.95 at 100 and 500: band scores 0.9, 0.95 -> lower median
    assert (chosen.score_threshold, chosen.min_goal_pixels) == (0.9, 500)
    per_score = best_per_score(scores, 1.0)
    assert [(v, b.false_accepted if b else None) for v, b in per_score] == [
        (0.8, 1),
        (0.9, 0),
        (0.95, 0),
    ]
    assert "| **0.9** | **500** |" in score_table(per_score, chosen)
    with pytest.raises(TuningInputError, match=r"score 0.99 was not recorded"):
        sweep(samples, [0], [0.0], [0.99])
    # an older recording (no ladder) offers only the score it ran at
    old = labelled_evidence(RECORDS, score=0.8).samples
    assert all(s.goal_pixels_by_score == {0.8: s.goal_pixels} for s in old)


def test_the_recorded_score_is_the_verification_setting_or_else_the_mappers() -> None:
    assert recorded_score({"verify": {"score_threshold": 0.9}, "mapper": {}}) == 0.9
    assert recorded_score({"verify": {}, "mapper": {"category_score_threshold": 0.7}}) == 0.7


def test_tune_verify_cli_chooses_the_score_threshold_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "rec"
    run.mkdir()
    agent = {"verify": {"enabled": True, "min_goal_pixels": 0, "min_goal_share": 0.0,
                        "score_threshold": 0.8}}  # fmt: skip
    (run / "summary.json").write_text(json.dumps({"config": {"agent": agent}}))
    (run / "episodes.jsonl").write_text("\n".join(json.dumps(r) for r in LADDERED) + "\n")
    args = ["tune", "verify", str(run), "--min-true-kept", "1", "--pixels", "0,100,500,1000"]
    assert main([*args, "--shares", "0"]) == 0
    out = capsys.readouterr().out
    assert "--verify-score-threshold 0.9 --verify-min-goal-pixels 500" in out
    assert main([*args, "--scores", "0.8", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["chosen"]["score_threshold"] == 0.8
    assert figures["chosen"]["false_accepted"] == 1
