"""Habitat's ObjectNav metrics, checked by hand."""

from __future__ import annotations

import pytest

from fsenav.sim.metrics import path_length_m, soft_spl, spl, success


def test_success_needs_stop_and_distance_below_threshold() -> None:
    """Success needs STOP and d_T < 0.1 m: not at 0.1 m exactly, not without STOP."""
    assert success(True, 0.05) == 1.0
    assert success(True, 0.1) == 0.0
    assert success(False, 0.0) == 0.0
    assert success(True, 0.3, success_distance_m=0.5) == 1.0


def test_spl_by_hand() -> None:
    """Failure -> SPL 0; the shortest path -> 1; a path twice as long -> 0.5; a path shorter
    than d_0 (possible with a goal radius) is capped at 1."""
    assert spl(0.0, 5.0, 5.0) == 0.0
    assert spl(1.0, 5.0, 5.0) == 1.0
    assert spl(1.0, 5.0, 10.0) == 0.5
    assert spl(1.0, 5.0, 4.0) == 1.0
    assert spl(1.0, 0.0, 0.0) == 1.0


def test_soft_spl_by_hand() -> None:
    """Soft SPL: ending half way along the shortest path scores 0.5; half way after walking
    twice d_0 scores 0.25; getting farther than the start scores 0; reaching it along the
    shortest path scores 1."""
    assert soft_spl(2.5, 5.0, 2.5) == pytest.approx(0.5)
    assert soft_spl(2.5, 5.0, 10.0) == pytest.approx(0.25)
    assert soft_spl(7.0, 5.0, 3.0) == 0.0
    assert soft_spl(0.0, 5.0, 5.0) == 1.0


def test_negative_distances_are_rejected() -> None:
    """A negative distance is a programming error and raises ValueError."""
    with pytest.raises(ValueError):
        spl(1.0, -1.0, 2.0)
    with pytest.raises(ValueError):
        soft_spl(1.0, 2.0, -0.1)


def test_path_length_sums_step_displacements() -> None:
    """L sums the displacements: a 3-4 leg and a 1 m leg give 6 m; one pose gives 0."""
    assert path_length_m([[0, 0, 0], [3, 0, 4], [3, 0, 5]]) == pytest.approx(6.0)
    assert path_length_m([[1, 0, 1]]) == 0.0
