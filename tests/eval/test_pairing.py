"""Two runs paired by episode: outcome transitions, successes gained and lost, steps where both
succeed, and the report's --paired flag."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from fsenav.cli import main
from fsenav.eval.pairing import PairingError, pair_runs, paired_table


def _rec(eid: str, outcome: str, steps: int) -> dict:
    return {"episode_id": eid, "outcome": outcome, "steps": steps}


FIRST = [
    _rec("a", "success", 100),
    _rec("b", "false_positive_stop", 40),
    _rec("c", "success", 200),
    _rec("d", "success", 50),
    _rec("only_first", "success", 10),
]
SECOND = [
    _rec("a", "success", 110),
    _rec("b", "success", 300),
    _rec("c", "success", 210),
    _rec("d", "timeout_goal_seen", 500),
    _rec("only_second", "success", 10),
]


def test_pairing_counts_transitions_and_the_steps_of_episodes_both_succeed() -> None:
    """a, c succeed in both (steps 150 -> 160, +6.7%), b is gained, d lost; ids in one run
    only are left out."""
    paired = pair_runs(FIRST, SECOND)
    assert paired.episodes == 4
    assert paired.transitions == {
        "success": {"success": 2, "timeout_goal_seen": 1},
        "false_positive_stop": {"success": 1},
    }
    assert (paired.gained, paired.lost, paired.both_succeed) == (1, 1, 2)
    assert paired.steps_first == 150.0 and paired.steps_second == 160.0
    text = paired_table("off", "on", paired)
    assert "| false_positive_stop | 1 | 0 |" in text
    assert "mean steps 150.0 -> 160.0 (+6.7%)" in text


def test_no_common_episode_is_an_error_and_no_common_success_has_no_steps() -> None:
    with pytest.raises(PairingError, match="share no episode"):
        pair_runs(FIRST[:1], [_rec("z", "success", 1)])
    paired = pair_runs([_rec("a", "success", 5)], [_rec("a", "stuck", 500)])
    assert paired.both_succeed == 0 and math.isnan(paired.steps_first)


def _run_folder(folder: Path, records: list[dict]) -> None:
    folder.mkdir()
    (folder / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    summary = {"method": "frontier", "seg": "gt", "episodes": len(records), "success": 0.5,
               "spl": 0.1, "soft_spl": 0.1, "distance_to_goal": 1.0,
               "ci95": {k: {"mean": 0.5, "ci95_low": 0.4, "ci95_high": 0.6}
                        for k in ("success", "spl", "soft_spl", "distance_to_goal")}}  # fmt: skip
    (folder / "summary.json").write_text(json.dumps(summary))


def test_report_paired_prints_the_transitions_and_wants_two_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _run_folder(tmp_path / "off", FIRST)
    _run_folder(tmp_path / "on", SECOND)
    assert main(["report", str(tmp_path / "off"), str(tmp_path / "on"), "--paired"]) == 0
    out = capsys.readouterr().out
    assert "Paired by episode (4 in both)" in out and "Successes gained 1, lost 1" in out
    assert main(["report", str(tmp_path / "off"), "--paired"]) == 2
    assert "exactly two runs" in capsys.readouterr().err
