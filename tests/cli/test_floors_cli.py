"""Claims about the ``--floors`` setting of the CLI."""

from __future__ import annotations

from pathlib import Path

import pytest

from fsenav.cli import main
from fsenav.cli.common import DEFAULT_FLOORS
from fsenav.sim.houses import HouseConfig


def test_cli_floors_outside_homes_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Several storeys outside the homes world: exit 2 and one line saying why."""
    args = ["dataset", "generate", "--split", "val", "--houses", "1", "--episodes-per-house"]
    assert main([*args, "1", "--out", str(tmp_path), "--floors", "2", "--world", "simple"]) == 2
    err = capsys.readouterr().err.strip()
    assert "homes world only" in err and "\n" not in err


def test_floors_default_spelled_once() -> None:
    """The CLI's ``--floors`` default is :attr:`HouseConfig.floors`'s."""
    assert HouseConfig().floors == DEFAULT_FLOORS


@pytest.mark.parametrize(
    "args",
    [
        ["view", "--house-seed", "3", "--floors", "2", "--world", "simple"],
        ["headroom", "--floors", "2", "--world", "zoned"],
        ["train", "--method", "fse", "--floors", "2", "--world", "default"],
        ["train", "--method", "fse", "--floors", "4", "--world", "homes"],
    ],
)
def test_view_headroom_and_train_check_floors_before_building(
    args: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Two storeys outside the homes world (also under the simple world's old name), or four
    anywhere: exit 2 and one line, before any house is built or anything written."""
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert ("homes world only" in err or "1, 2 or 3" in err) and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_train_on_the_map_level_world_refuses_several_storeys(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The map-level world draws one storey's top-down layers: --floors 2 --sim map is a
    one-line error naming --sim render."""
    args = ["train", "--method", "fse", "--floors", "2", "--world", "homes", "--sim", "map"]
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "--sim render" in err and "\n" not in err


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--sim", "pixels"], "expected one of: map, render"),
        (["--sim", "map", "--floors", "2", "--world", "homes"], "use --sim render"),
    ],
)
def test_headroom_checks_its_env_before_playing(
    extra: list[str], expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`headroom --sim`: an unknown env, or the one-storey map-level env asked for two
    storeys, is exit 2 and one line, and no results file is written."""
    out = tmp_path / "h.json"
    assert main(["headroom", "--houses", "1", *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and "\n" not in err
    assert not out.exists()
