"""`fsenav eval` picks the committed checkpoint trained in the dataset's world."""

from __future__ import annotations

from pathlib import Path

import pytest

from fsenav.core.observations import CameraConfig
from fsenav.eval.methods import LEARNED, LEARNED_BY_WORLD, default_checkpoint, trained_world
from fsenav.eval.runner import EvalConfig, dataset_world, resolve_checkpoint
from fsenav.policy.checkpoint import load_policy
from fsenav.sim.episodes import write_manifest
from fsenav.sim.houses import WORLDS

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("key", "path"), sorted(LEARNED_BY_WORLD.items()))
def test_world_checkpoints_are_committed_and_of_their_method(
    key: tuple[str, str], path: Path
) -> None:
    method, world = key
    assert world in WORLDS and world != "default"
    assert path.is_file()
    assert load_policy(path, (method,)).io.method == method


def test_the_zoned_val_split_gets_the_zoned_policy(tmp_path: Path) -> None:
    """The committed zoned val split names its world; fse and semexp there run their zoned
    checkpoints, fse-no-frontier-map (none trained there) the default world's, and an
    explicit checkpoint or a map-based method is left as it is."""
    data = REPO / "data" / "objectnav-zoned"
    assert dataset_world(data, "val") == "zoned"
    assert (
        resolve_checkpoint(EvalConfig("fse", "val", tmp_path), data, "val")
        == (LEARNED_BY_WORLD[("fse", "zoned")])
    )
    assert (
        resolve_checkpoint(EvalConfig("semexp", "val", tmp_path), data, "val")
        == (LEARNED_BY_WORLD[("semexp", "zoned")])
    )
    no_map = EvalConfig("fse-no-frontier-map", "val", tmp_path)
    assert resolve_checkpoint(no_map, data, "val") == LEARNED["fse-no-frontier-map"]
    mine = tmp_path / "mine.pt"
    assert resolve_checkpoint(EvalConfig("fse", "val", tmp_path, checkpoint=mine), data, "val") == (
        mine
    )
    assert resolve_checkpoint(EvalConfig("frontier", "val", tmp_path), data, "val") is None


def test_old_homes_and_manifest_less_datasets_get_the_simple_world_policy(tmp_path: Path) -> None:
    """A split written under the simple world's old name, one without a manifest (old, or a
    Habitat episode file alone) and a homes split (no policy trained there) all run the
    committed checkpoints of the simple world."""
    (tmp_path / "a").mkdir()
    write_manifest(tmp_path / "a", {"house_1": 1}, "a", 0, world="default")
    (tmp_path / "b").mkdir()  # no scenes.json (e.g. a Habitat episode file alone)
    for split in ("a", "b"):
        assert dataset_world(tmp_path, split) == "default"
        config = EvalConfig("fse", split, tmp_path)
        assert resolve_checkpoint(config, tmp_path, split) == LEARNED["fse"]
    assert default_checkpoint("fse-no-frontier-map", "zoned") == LEARNED["fse-no-frontier-map"]
    homes = REPO / "data" / "objectnav-homes"
    assert dataset_world(homes, "val") == "homes"
    for method in ("fse", "semexp"):
        assert (
            resolve_checkpoint(EvalConfig(method, "val", tmp_path), homes, "val")
            == (LEARNED[method])
        )
        assert trained_world(LEARNED[method]) == "simple"


def test_the_committed_checkpoints_name_their_world(tmp_path: Path) -> None:
    """Each committed policy's training world is known (the world-specific ones their world,
    the rest the simple world), and any other file's is not."""
    for method, path in LEARNED.items():
        assert trained_world(path) == "simple", method
    for (_, world), path in LEARNED_BY_WORLD.items():
        assert trained_world(path) == world
    assert trained_world(tmp_path / "fse.pt") is None


def test_an_evaluation_on_the_zoned_split_records_the_zoned_policy(tmp_path: Path) -> None:
    """One zoned val episode (160x120, ground truth) run by semexp without --checkpoint: the
    summary records the zoned checkpoint it ran and, with results.md, the world it was
    trained in; the episode has Habitat's metrics."""
    from fsenav.eval.runner import run_evaluation

    config = EvalConfig(
        "semexp",
        "val",
        tmp_path,
        dataset_dir=REPO / "data" / "objectnav-zoned",
        episodes=1,
        workers=1,
        seg="gt",
        camera=CameraConfig(width_px=160, height_px=120),
    )
    summary = run_evaluation(config, progress=False)
    assert summary["config"]["checkpoint"] == str(LEARNED_BY_WORLD[("semexp", "zoned")])
    assert summary["episodes"] == 1 and 0.0 <= summary["spl"] <= summary["success"] <= 1.0
    assert summary["provenance"]["policy"]["trained_in_world"] == "zoned"
    assert summary["provenance"]["episodes_world"] == "zoned"
    assert "segmenter" not in summary["provenance"]  # ground truth
    table = (tmp_path / "results.md").read_text().splitlines()
    assert table[2] == (
        "Policy semexp-zoned-bc.pt (committed, trained in the zoned world); episodes of the "
        "zoned world."
    )
