"""The agent on ROS in a closed loop: a real ROS master, node ``fsenav`` and ``fsenav ros sim``.

Each process runs in its own process group, killed by the fixtures even when a test fails
(:mod:`ros_procs`).
Skipped only where rospy cannot be imported (``make setup`` installs it on Debian).
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from ros_procs import FSENAV, REPO, background, roscore, run
from rosbags.highlevel import AnyReader

from fsenav.agent import AgentConfig
from fsenav.cli import main
from fsenav.core.observations import CameraConfig
from fsenav.eval.methods import make_agent
from fsenav.sim.env import EnvConfig, ObjectNavEnv
from fsenav.viz.step_log import read_step_log

if importlib.util.find_spec("rospy") is None:
    pytest.skip("rospy is not importable (run `make setup`)", allow_module_level=True)

SIMPLE = ["--dataset-dir", str(REPO / "data" / "objectnav")]
"""The simple world's val split, whose episode :data:`EPISODE` these tests pin."""
EPISODE = 3
"""A short val episode FSE finds with ground-truth semantics at 160x120 (26 steps, with the
verification before STOP)."""
SIZE = "160x120"
CAMERA = CameraConfig(normalize_depth=False).with_size(160, 120)
METRICS = ("success", "spl", "soft_spl", "distance_to_goal", "steps", "collisions")


@pytest.fixture(scope="module")
def ros_env(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A roscore on a free port; the environment that points nodes at it."""
    with roscore(tmp_path_factory.mktemp("ros_home")) as env:
        yield env


@pytest.fixture(scope="module")
def fsenav_node(
    ros_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory
) -> Iterator[subprocess.Popen[str]]:
    """``fsenav ros run`` (FSE, ground-truth semantics, seed 0) waiting for its target."""
    cmd = [*FSENAV, "ros", "run", "--seg", "gt", "--size", SIZE, "--seed", "0"]
    with (
        (tmp_path_factory.mktemp("node") / "node.log").open("w") as log,
        background(cmd, ros_env, log) as node,
    ):
        yield node


def _in_process_episode() -> dict[str, Any]:
    """The same episode with the agent called directly (what `fsenav ros sim` must match)."""
    env = ObjectNavEnv.from_dataset(
        REPO / "data" / "objectnav", "val", EnvConfig(camera=CAMERA, semantic_sensor=True)
    )
    agent = make_agent("fse", "gt", AgentConfig(camera=CAMERA))
    obs, info = env.reset(options={"episode_index": EPISODE})
    agent.reset(seed=0)
    actions = []
    while True:
        actions.append(int(agent.act(obs)))
        obs, _, terminated, truncated, info = env.step(actions[-1])
        if terminated or truncated:
            break
    return {
        "actions": actions,
        **{k: info[k] for k in METRICS},
        "path_length_m": info["path_length_m"],
    }


def test_the_ros_closed_loop_reproduces_the_in_process_episode(
    ros_env: dict[str, str], fsenav_node: subprocess.Popen[str]
) -> None:
    """Frames, odometry and the target over a real ROS master, actions back: the episode
    ends as the in-process run does (same 26 actions, same success, SPL and path)."""
    out = run(
        [*FSENAV, "ros", "sim", *SIMPLE, "--episode", str(EPISODE), "--semantic", "--size", SIZE],
        ros_env,
        timeout_s=60,
    )
    on_ros = json.loads(out.strip().splitlines()[-1])
    expected = _in_process_episode()
    assert on_ros["object_category"] == "chair"
    assert on_ros["actions"] == expected["actions"]
    assert len(on_ros["actions"]) == 26 and on_ros["actions"][-1] == 0
    assert {k: on_ros[k] for k in expected} == expected
    assert on_ros["success"] == 1.0
    assert fsenav_node.poll() is None


def test_a_bag_recorded_by_ros_sim_replays_offline_to_the_live_actions(
    ros_env: dict[str, str], fsenav_node: subprocess.Popen[str], tmp_path: Path
) -> None:
    """``ros sim --record`` writes a ROS 1 bag of the frames and the node's outputs (one
    action message per step, its maps and status); ``fsenav replay`` of that bag, without
    ROS, logs the live run's 26 actions step by step."""
    bag = tmp_path / "live.bag"
    cmd = [*FSENAV, "ros", "sim", *SIMPLE, "--episode", str(EPISODE), "--semantic", "--size", SIZE]
    live = json.loads(run([*cmd, "--record", str(bag)], ros_env, 60).strip().splitlines()[-1])
    assert live["bag"] == str(bag) and len(live["actions"]) == 26
    counts = live["bag_messages"]
    assert counts["/fsenav/action"] == 26 and counts["/camera/color/image_raw"] == 26
    assert counts["/fsenav/map"] == 26 and counts["/fsenav/semantic_map"] == 26
    assert counts["/fsenav/status"] >= 26 and counts["/fsenav/target"] == 1
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/fsenav/action"]
        recorded = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages(conns)]
    assert recorded == live["actions"]
    out = tmp_path / "replay"
    args = ["replay", str(bag), "--target", "chair", "--seg", "gt", "--size", SIZE]
    assert main([*args, "--out", str(out)]) == 0
    log = read_step_log(out / "live_steps.jsonl")
    assert [r["action"] for r in log] == live["actions"]
    assert fsenav_node.poll() is None


def test_the_node_logs_and_counts_bad_input_and_keeps_acting(
    ros_env: dict[str, str], fsenav_node: subprocess.Popen[str]
) -> None:
    """An unknown target, a zero-focal camera_info, a wrong-size image, a NaN pose and an
    out-of-order stamp are each counted and skipped; all-NaN depth (no reading) and the next
    valid frame are acted on, and the node is still running."""
    out = run([sys.executable, str(Path(__file__).with_name("poke_node.py"))], ros_env, 60)
    report = json.loads(out.strip().splitlines()[-1])
    status = report["status"]
    assert status["errors"] == {"target": 1, "camera_info": 1, "frame": 3}
    assert "before the last one" in status["last_error"]
    assert status["target"] == "bed" and status["mode"] == "navigating"
    assert status["step"] == 2 and status["frames"] == report["frames_before"] + 5
    assert all(a in (0, 1, 2, 3) for a in report["actions"]) and len(report["actions"]) == 2
    assert fsenav_node.poll() is None
