"""The agent on ROS in a closed loop: a real ROS master, node ``fsenav`` and ``fsenav ros sim``.

Each process runs in its own process group, killed by the fixtures even when a test fails.
Skipped only where rospy cannot be imported (``make setup`` installs it on Debian).
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time
import xmlrpc.client
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fsenav.agent import AgentConfig
from fsenav.core.observations import CameraConfig
from fsenav.eval.methods import make_agent
from fsenav.sim.env import EnvConfig, ObjectNavEnv

if importlib.util.find_spec("rospy") is None:
    pytest.skip("rospy is not importable (run `make setup`)", allow_module_level=True)

REPO = Path(__file__).resolve().parents[2]
EPISODE = 3
"""A short val episode FSE finds with ground-truth semantics at 160x120 (25 steps)."""
SIZE = "160x120"
CAMERA = CameraConfig(normalize_depth=False).with_size(160, 120)
METRICS = ("success", "spl", "soft_spl", "distance_to_goal", "steps", "collisions")
FSENAV = [sys.executable, "-c", "from fsenav.cli import run; run()"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(proc: subprocess.Popen[str]) -> None:
    """SIGTERM to the process group, SIGKILL if it is still there after 5 s."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)
        except ProcessLookupError:
            pass


@pytest.fixture(scope="module")
def ros_env(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A roscore on a free port; the environment that points nodes at it."""
    home = tmp_path_factory.mktemp("ros_home")
    port = _free_port()
    env = dict(os.environ)
    env.update(
        ROS_MASTER_URI=f"http://127.0.0.1:{port}",
        ROS_IP="127.0.0.1",
        ROS_HOME=str(home),
        ROS_LOG_DIR=str(home / "log"),
        PYTHONPATH=os.pathsep.join([str(REPO / "src"), env.get("PYTHONPATH", "")]),
    )
    env.pop("ROS_HOSTNAME", None)
    core = subprocess.Popen(
        ["roscore", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        master = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
        deadline = time.monotonic() + 20
        while True:
            try:
                master.getPid("/fsenav_test")
                break
            except OSError:
                if time.monotonic() > deadline or core.poll() is not None:
                    raise RuntimeError("roscore did not come up") from None
                time.sleep(0.1)
        yield env
    finally:
        _stop(core)


@pytest.fixture(scope="module")
def fsenav_node(
    ros_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory
) -> Iterator[subprocess.Popen[str]]:
    """``fsenav ros run`` (FSE, ground-truth semantics, seed 0) waiting for its target."""
    log = (tmp_path_factory.mktemp("node") / "node.log").open("w")
    node = subprocess.Popen(
        [*FSENAV, "ros", "run", "--seg", "gt", "--size", SIZE, "--seed", "0"],
        env=ros_env,
        stdout=log,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        yield node
    finally:
        _stop(node)
        log.close()


def _run(cmd: list[str], env: dict[str, str], timeout_s: float) -> str:
    done = subprocess.run(
        cmd, env=env, capture_output=True, text=True, timeout=timeout_s, start_new_session=True
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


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
    ends as the in-process run does (same 25 actions, same success, SPL and path)."""
    out = _run(
        [*FSENAV, "ros", "sim", "--episode", str(EPISODE), "--semantic", "--size", SIZE],
        ros_env,
        timeout_s=60,
    )
    on_ros = json.loads(out.strip().splitlines()[-1])
    expected = _in_process_episode()
    assert on_ros["object_category"] == "chair"
    assert on_ros["actions"] == expected["actions"]
    assert len(on_ros["actions"]) == 25 and on_ros["actions"][-1] == 0
    assert {k: on_ros[k] for k in expected} == expected
    assert on_ros["success"] == 1.0
    assert fsenav_node.poll() is None


def test_the_node_logs_and_counts_bad_input_and_keeps_acting(
    ros_env: dict[str, str], fsenav_node: subprocess.Popen[str]
) -> None:
    """An unknown target, a zero-focal camera_info, a wrong-size image, a NaN pose and an
    out-of-order stamp are each counted and skipped; all-NaN depth (no reading) and the next
    valid frame are acted on, and the node is still running."""
    out = _run([sys.executable, str(Path(__file__).with_name("poke_node.py"))], ros_env, 60)
    report = json.loads(out.strip().splitlines()[-1])
    status = report["status"]
    assert status["errors"] == {"target": 1, "camera_info": 1, "frame": 3}
    assert "before the last one" in status["last_error"]
    assert status["target"] == "bed" and status["mode"] == "navigating"
    assert status["step"] == 2 and status["frames"] == report["frames_before"] + 5
    assert all(a in (0, 1, 2, 3) for a in report["actions"]) and len(report["actions"]) == 2
    assert fsenav_node.poll() is None
