"""``fsenav ros``'s command line (no ROS master needed)."""

from __future__ import annotations

import pytest

from fsenav.cli import main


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
