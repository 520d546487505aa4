"""``fsenav ros``'s command line (no ROS master needed)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from fsenav.cli import main
from fsenav.ros.config import SimNodeConfig
from fsenav.sim.env import EnvConfig, ObjectNavEnv

REPO = Path(__file__).resolve().parents[2]
SIMPLE = REPO / "data" / "objectnav"
"""The simple world's val split (not the default dataset): the episode these tests play."""


def test_a_word_that_is_not_a_remapping_is_a_one_line_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Positional words after ``fsenav ros run`` must be ROS ``NAME:=VALUE`` remappings."""
    assert main(["ros", "run", "--target", "chair", "odom"]) == 2
    err = capsys.readouterr().err
    assert err == "fsenav: error: not a ROS remapping (NAME:=VALUE): odom\n"


def test_ros_sim_reads_its_defaults_from_the_sim_node_config(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``--help`` shows the defaults of :class:`fsenav.ros.config.SimNodeConfig`."""
    assert main(["ros", "sim", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "(default: 640x480)" in out and "(default: val)" in out and "(default: 0)" in out


def test_a_recording_must_be_named_as_a_ros_1_bag(capsys: pytest.CaptureFixture[str]) -> None:
    """``ros sim --record`` writes ROS 1 bags, whose names end in ``.bag``."""
    assert main(["ros", "sim", "--record", "episode.mcap"]) == 2
    err = capsys.readouterr().err
    assert err == "fsenav: error: --record episode.mcap: a ROS 1 bag's name ends in .bag\n"


def test_replay_reads_its_defaults_from_the_node_config_and_topics(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``fsenav replay --help`` shows the node's topics and its sync slop as defaults."""
    assert main(["replay", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "(default: /camera/color/image_raw)" in out and "(default: /odom)" in out
    assert "(default: 0.05)" in out and "(default: 640x480)" in out


def test_an_unknown_noise_preset_is_a_one_line_usage_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``ros sim --noise`` takes the presets of ``fsenav eval --noise`` and names them."""
    assert main(["ros", "sim", "--noise", "loud"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--noise: invalid choice: 'loud'" in err and "robot" in err


@pytest.mark.skipif(importlib.util.find_spec("rospy") is None, reason="rospy is not importable")
def test_the_simulator_node_plays_its_noise_preset() -> None:
    """``ros sim --noise depth`` publishes the D455 model's depth and ``drift`` a drifting
    odometry; ``none`` the exact simulator's frames; the same seed the same noise."""
    from fsenav.ros.sim import sim_env

    camera = SimNodeConfig().camera.with_size(160, 120)

    def frames(noise: str) -> list[dict]:
        config = SimNodeConfig(episode=3, noise=noise, camera=camera, dataset_dir=SIMPLE)
        env = sim_env(config)
        obs, _ = env.reset(options={"episode_index": 3})
        seen = [obs]
        for _ in range(4):
            obs, *_ = env.step(1)
            seen.append(obs)
        env.close()
        return seen

    exact = ObjectNavEnv.from_dataset(SIMPLE, "val", EnvConfig(camera=camera))
    first, _ = exact.reset(options={"episode_index": 3})
    exact.close()
    none, depth, drift = frames("none"), frames("depth"), frames("drift")
    np.testing.assert_array_equal(none[0]["depth"], first["depth"])
    assert float(np.mean(depth[0]["depth"] != first["depth"])) > 0.5  # noise on every reading
    np.testing.assert_array_equal(drift[0]["depth"], first["depth"])
    assert not np.array_equal(drift[-1]["gps"], none[-1]["gps"])  # odometry drifts as it moves
    np.testing.assert_array_equal(frames("depth")[-1]["depth"], depth[-1]["depth"])
