"""Verification before STOP: the confirmation rule on hand-made frames, and the phase in the
agent on scripted episodes of the embedded simulator."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fsenav.agent import AgentConfig, NavAgent
from fsenav.cli import build_parser
from fsenav.cli.evaluate import agent_config
from fsenav.core.actions import Action
from fsenav.core.categories import category_id
from fsenav.core.geometry import CameraIntrinsics, Pose2D
from fsenav.core.grid import GridSpec
from fsenav.core.observations import CameraConfig
from fsenav.eval.runner import EvalConfig, run_evaluation
from fsenav.perception.segmenter import GroundTruthSegmenter
from fsenav.policy.classical import NearestFrontierSelector
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.sim.episodes import load_split
from fsenav.verification import (
    Verdict,
    VerifyConfig,
    ViewEvidence,
    bearing_error_rad,
    confirms,
    dilate_mask,
    view_evidence,
)

CAMERA = CameraConfig(width_px=160, height_px=120)
DATASET = Path(__file__).resolve().parents[1] / "data" / "objectnav"
EPISODES = load_split(DATASET, "val")
EASY = min(range(len(EPISODES)), key=lambda i: EPISODES[i].info.geodesic_distance)
ON = VerifyConfig(enabled=True)
OFF = VerifyConfig(enabled=False)

# ----------------------------------------------------------------------------- the rule

INTRINSICS = CameraIntrinsics.from_hfov_deg(16, 12, 79.0)
GRID = GridSpec(100, 0.05, -2.5, -2.5)
"""5 cm cells from -2.5 m to 2.5 m; the agent stands at the origin facing +x."""


def _wall_component() -> np.ndarray:
    """Cells of a thin object 1.00-1.05 m in front of the agent, 2 m wide (column 70)."""
    mask = np.zeros((100, 100), bool)
    mask[30:70, 70] = True
    return mask


def _evidence(depth_m: np.ndarray, scores: np.ndarray, score: float = 0.8) -> ViewEvidence:
    return view_evidence(
        depth_m, scores, Pose2D(0.0, 0.0, 0.0), INTRINSICS, GRID, _wall_component(),
        score_threshold=score, camera_height_m=0.88, max_depth_m=5.0, vision_range_m=3.2,
        min_height_m=0.1,
    )  # fmt: skip


def _frame() -> tuple[np.ndarray, np.ndarray]:
    """Depth 1.02 m on rows 0-3, columns 4-11 (32 pixels on the object, all above the camera),
    no return elsewhere; goal scores 0.5 there, at least 0.85 on the left half (16 pixels: 0.85
    on column 4, 0.93 on column 5, 1.0 on columns 6-7) and 1.0 on a row without depth."""
    depth = np.zeros((12, 16), np.float32)
    depth[0:4, 4:12] = 1.02
    scores = np.zeros((12, 16), np.float32)
    scores[0:4, 4:12] = 0.5
    scores[0:4, 4:8] = 1.0
    scores[0:4, 4] = 0.85
    scores[0:4, 5] = 0.93
    scores[10, :] = 1.0
    return depth, scores


def test_a_goal_scored_blob_over_the_component_is_counted_exactly() -> None:
    """Of the 32 pixels whose points fall on the component, the 16 scored >= 0.8 are goal
    pixels; the goal-scored row without a depth return counts for nothing. The score ladder
    (0.8, 0.9, 0.95, 0.98, 0.99) counts 16, 12 (not column 4's 0.85), then 8 (columns 6-7);
    a score threshold of 0.95 makes 8 of them goal pixels."""
    assert _evidence(*_frame()) == ViewEvidence(
        component_pixels=32, goal_pixels=16, goal_pixels_by_score=(16, 12, 8, 8, 8)
    )
    assert _evidence(*_frame(), score=0.95).goal_pixels == 8


def test_goal_scores_off_the_component_do_not_count() -> None:
    """The goal-scored half moved to 2 m (off the component, still on the grid) leaves 16
    component pixels, none goal-scored; and points below ``min_height_m`` are floor."""
    depth, scores = _frame()
    depth[0:4, 4:8] = 2.02
    assert _evidence(depth, scores) == ViewEvidence(16, 0, (0, 0, 0, 0, 0))
    low = view_evidence(
        *_frame(), Pose2D(0.0, 0.0, 0.0), INTRINSICS, GRID, _wall_component(),
        score_threshold=0.8, camera_height_m=0.88, max_depth_m=5.0, vision_range_m=3.2,
        min_height_m=2.0,
    )  # fmt: skip
    assert low == ViewEvidence(0, 0, (0, 0, 0, 0, 0))


def test_the_rule_needs_both_the_count_and_the_share() -> None:
    """32 pixels, 16 of them goal: confirmed at 16 pixels and a 0.5 share, rejected at 17
    pixels or a 0.51 share; nothing seen is never confirmed."""
    evidence = ViewEvidence(32, 16)
    rule = VerifyConfig(min_goal_pixels=16, min_goal_share=0.5)
    assert confirms(evidence, rule)
    assert not confirms(evidence, replace(rule, min_goal_pixels=17))
    assert not confirms(evidence, replace(rule, min_goal_share=0.51))
    assert not confirms(ViewEvidence(0, 0), VerifyConfig(min_goal_pixels=0, min_goal_share=0.0))
    assert ViewEvidence(32, 16) + ViewEvidence(8, 8) == ViewEvidence(40, 24)
    assert ViewEvidence(0, 0) + ViewEvidence(8, 8, (8, 4, 2, 1, 0)) == ViewEvidence(
        8, 8, (8, 4, 2, 1, 0)
    )
    assert ViewEvidence(8, 8, (8, 4, 2, 1, 0)) + ViewEvidence(2, 1, (1, 0, 0, 0, 0)) == (
        ViewEvidence(10, 9, (9, 4, 2, 1, 0))
    )


def test_dilation_and_bearing() -> None:
    """A cell grows to a 3x3 (5x5) square, clipped at the border (the corner cell's square
    adds column 5 of rows 0-2 to the centre's 5x5); a point to the left of the heading has a
    positive bearing error (where TURN_LEFT turns)."""
    mask = np.zeros((6, 6), bool)
    mask[2, 2] = mask[0, 5] = True
    assert dilate_mask(mask, 1).sum() == 9 + 4
    assert dilate_mask(mask, 2)[0:5, 0:5].all() and dilate_mask(mask, 2).sum() == 25 + 3
    assert bearing_error_rad(Pose2D(0.0, 0.0, 0.0), 0.0, 1.0) == pytest.approx(math.pi / 2)
    assert bearing_error_rad(Pose2D(0.0, 0.0, math.pi / 2), 1.0, 0.0) == pytest.approx(-math.pi / 2)


# ----------------------------------------------------------------------------- the phase


@pytest.fixture(scope="module")
def env() -> Iterator[ObjectNavEnv]:
    e = ObjectNavEnv.from_dataset(DATASET, "val", EnvConfig(semantic_sensor=True, camera=CAMERA))
    yield e
    e.close()


class FarDecoySegmenter:
    """Ground truth, but pixels of category ``decoy`` seen farther than 1.5 m also score as
    the goal: a false positive that a look from close by does not repeat."""

    def __init__(self, goal: int, decoy: int) -> None:
        self.gt = GroundTruthSegmenter()
        self.goal, self.decoy = goal, decoy

    def segment(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        scores = self.gt.segment(observations)
        depth_m = CAMERA.min_depth_m + observations["depth"][..., 0] * (
            CAMERA.max_depth_m - CAMERA.min_depth_m
        )
        far = (observations["semantic"][..., 0] == self.decoy) & (depth_m > 1.5)
        scores[self.goal - 1][far] = 1.0
        return scores


def _episode(
    env: ObjectNavEnv, index: int, verify: VerifyConfig, decoy: int | None = None, steps: int = 500
) -> tuple[NavAgent, list[int], dict]:
    """Run the nearest-frontier agent; at every decision, the object goal avoids the rejected
    cells (asserted here)."""
    obs, info = env.reset(options={"episode_index": index})
    goal = category_id(env.episode.object_category)
    segmenter = GroundTruthSegmenter() if decoy is None else FarDecoySegmenter(goal, decoy)
    config = AgentConfig(downsample=1, camera=CAMERA, verify=verify)
    agent = NavAgent(NearestFrontierSelector(), segmenter, config)
    agent.reset(seed=0)
    actions: list[int] = []
    for _ in range(steps):
        actions.append(agent.act(obs))
        rejected, target = agent.state.rejected_global, agent.state.goal
        if rejected is not None and target is not None and target.kind == "object":
            i, j = target.cells_global_ij.T
            assert not rejected[i, j].any()
        obs, _, terminated, truncated, info = env.step(actions[-1])
        if terminated or truncated:
            break
    return agent, actions, info


def test_a_wrong_object_is_rejected_and_the_true_one_confirmed(env: ObjectNavEnv) -> None:
    """Episode 0 (find a bed) with chairs seen from afar scored as bed: without verification
    the agent STOPs at a chair after 19 steps, 4.55 m from the goal; with it, two chair
    components are rejected (10764 and 4 pixels on them, none scored bed; marked, never a goal
    again), the agent explores on and STOPs once, confirmed, at the bed (success, 67 steps)."""
    assert EPISODES[0].object_category == "bed"
    _, actions, info = _episode(env, 0, OFF, decoy=1)
    assert (len(actions), actions[-1], info["success"]) == (19, Action.STOP, 0.0)
    assert info["distance_to_goal"] == pytest.approx(4.55, abs=0.01)
    agent, actions, info = _episode(env, 0, ON, decoy=1)
    assert [v.confirmed for v in agent.state.verdicts] == [False, False, True]
    assert [v.evidence for v in agent.state.verdicts[:2]] == [
        ViewEvidence(10764, 0, (0, 0, 0, 0, 0)),
        ViewEvidence(4, 0, (0, 0, 0, 0, 0)),
    ]
    assert actions.count(Action.STOP) == 1 and actions[-1] == Action.STOP
    assert (len(actions), info["success"]) == (67, 1.0)
    assert agent.state.rejected_global is not None and agent.state.rejected_global.sum() > 0


def test_a_true_object_is_confirmed_in_two_views(env: ObjectNavEnv) -> None:
    """With ground truth on the easy episode the one verification confirms at once: a turn to
    face the bed's centroid, a view, a turn, a view and STOP (11402 of 18602 pixels on the
    component scored as the goal), two steps more than without it."""
    _, plain, _ = _episode(env, EASY, OFF)
    agent, actions, info = _episode(env, EASY, ON)
    assert info["success"] == 1.0 and len(actions) == len(plain) + 2
    (verdict,) = agent.state.verdicts
    assert verdict == Verdict(True, ViewEvidence(18602, 11402, (11402,) * 5), views=2, steps=3)
    assert agent.state.rejected_global is None


def test_the_phase_is_bounded(env: ObjectNavEnv) -> None:
    """With a bound of one action a two-view phase can never end in STOP: each verification
    rejects after its first action (a turn to face the component, or a view and a turn), and
    the agent never calls STOP in 120 steps."""
    agent, actions, _ = _episode(env, EASY, replace(ON, max_steps=1), steps=120)
    assert Action.STOP not in actions and agent.state.verdicts
    for verdict in agent.state.verdicts:
        assert not verdict.confirmed and verdict.steps == 1 and verdict.views <= 1


def test_off_the_agent_keeps_no_frames(env: ObjectNavEnv) -> None:
    """Off (the paper's pipeline, ``--no-verify``; on is the default) the agent keeps no
    frame, rejects nothing and verifies nothing."""
    assert AgentConfig().verify.enabled is True
    agent, _, _ = _episode(env, EASY, OFF, steps=5)
    assert agent.state.frame_depth_m is None and agent.state.rejected_global is None
    assert agent.state.verdicts == []


# ----------------------------------------------------------------------------- the flags


def test_the_flags_make_the_agent_config() -> None:
    """`eval` and `demo` flags set the mapper's evidence, the component size, every
    verification setting and when a new storey comes first; without them the config is the
    default one."""
    parser = build_parser()
    flags = [
        "--category-min-frames", "2", "--category-score-threshold", "0.6",
        "--target-min-cells", "5", "--verify", "--verify-views", "3",
        "--verify-min-goal-share", "0.4", "--verify-max-steps", "9",
        "--new-storey-after-steps", "0",
    ]  # fmt: skip
    for argv in (["eval", "--method", "frontier", "--out", "o"], ["demo"]):
        assert agent_config(parser.parse_args(argv)) == AgentConfig()
        config = agent_config(parser.parse_args(argv + flags))
        assert (config.mapper.category_min_frames, config.mapper.category_score_threshold) == (
            2,
            0.6,
        )
        assert config.target_min_cells == 5
        assert config.verify == VerifyConfig(enabled=True, views=3, min_goal_share=0.4, max_steps=9)
        assert config.floors.new_storey_after_steps == 0
        assert config.floors.max_storey_visits == AgentConfig().floors.max_storey_visits
    with pytest.raises(SystemExit):  # a negative step count is a usage error
        parser.parse_args(["demo", "--new-storey-after-steps", "-1"])


def test_the_verification_settings_reach_the_agent_and_the_summary(tmp_path: Path) -> None:
    """An evaluation with verification records its settings in summary.json's config and each
    episode's verdicts in episodes.jsonl."""
    config = EvalConfig(
        "frontier", str(DATASET / "val"), tmp_path, episodes=1, workers=1, seg="gt",
        camera=CAMERA, agent=AgentConfig(downsample=1, verify=replace(ON, min_goal_pixels=7)),
    )  # fmt: skip
    summary = run_evaluation(config, progress=False)
    agent = summary["config"]["agent"]
    assert agent["verify"]["enabled"] is True and agent["verify"]["min_goal_pixels"] == 7
    assert agent["camera"]["width_px"] == 160
    (record,) = [json.loads(line) for line in (tmp_path / "episodes.jsonl").open()]
    first = record["verdicts"][0]
    assert set(first) == {
        "confirmed", "component_pixels", "goal_pixels", "goal_pixels_by_score", "views", "steps",
    }  # fmt: skip
    assert list(first["goal_pixels_by_score"]) == ["0.8", "0.9", "0.95", "0.98", "0.99"]
    ladder = list(first["goal_pixels_by_score"].values())
    assert ladder == sorted(ladder, reverse=True) and ladder[0] <= first["component_pixels"]
    sums = summary["verification"]
    assert sums["phases"] == len(record["verdicts"]) >= 1
    assert sums["confirmed"] + sums["rejected"] == sums["phases"]
    assert sums["phase_steps"] == sum(v["steps"] for v in record["verdicts"])
    assert sums["phase_step_share"] == pytest.approx(sums["phase_steps"] / record["steps"])
    assert "## Verification before STOP" in (tmp_path / "results.md").read_text()


def test_the_pixel_threshold_scales_with_the_frame_size() -> None:
    """600 goal pixels at 160x120 are 38 at 40x30 (600 / 16, rounded up) and 2400 at 320x240;
    the share rule does not scale."""
    config = VerifyConfig(min_goal_pixels=600, min_goal_share=0.08)
    assert confirms(ViewEvidence(1000, 600), config)
    assert not confirms(ViewEvidence(1000, 599), config)
    assert confirms(ViewEvidence(100, 38), config, frame_pixels=40 * 30)
    assert not confirms(ViewEvidence(100, 37), config, frame_pixels=40 * 30)
    assert not confirms(ViewEvidence(10000, 2399), config, frame_pixels=320 * 240)
    assert not confirms(ViewEvidence(1000, 79), replace(config, min_goal_pixels=0))


def test_verification_settings_out_of_range_are_one_line_errors() -> None:
    """A score threshold outside (0, 1], no view, a share above 1: VerifyConfigError naming the
    setting; the flags reach it (``--verify-score-threshold``)."""
    from fsenav.verification import VerifyConfigError

    for bad, name in (
        ({"score_threshold": 0.0}, "score_threshold"),
        ({"score_threshold": 1.5}, "score_threshold"),
        ({"views": 0}, "views"),
        ({"min_goal_share": 1.2}, "min_goal_share"),
        ({"max_steps": 0}, "max_steps"),
    ):
        with pytest.raises(VerifyConfigError, match=name):
            VerifyConfig(**bad)
    args = build_parser().parse_args(
        ["eval", "--method", "frontier", "--out", "x", "--verify-score-threshold", "0.95"]
    )
    assert agent_config(args).verify.score_threshold == 0.95
