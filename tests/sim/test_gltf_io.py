"""Claims about glb + semantic JSON export and import."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from fsenav.core.errors import FsenavError
from fsenav.sim import gltf_io
from fsenav.sim.gltf_io import SceneFileError, load_scene, save_scene, semantic_path
from fsenav.sim.houses import generate_house
from fsenav.sim.scene import STRUCTURE_INSTANCE_ID, Pattern, Scene

MESH_FIELDS = ("positions", "normals", "colors", "colors2", "pattern", "instance_ids", "faces")


@pytest.fixture(scope="module")
def scene() -> Scene:
    return generate_house(11)


def test_round_trip_is_exact(scene: Scene, tmp_path: Path) -> None:
    """save then load gives back identical mesh arrays, objects, rooms, doors, light and ids."""
    path = tmp_path / "house.glb"
    save_scene(scene, path)
    back = load_scene(path)
    for name in MESH_FIELDS:
        a, b = getattr(scene.mesh, name), getattr(back.mesh, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    assert back.objects == scene.objects
    assert back.rooms == scene.rooms and back.doors == scene.doors
    assert back.lighting == scene.lighting
    assert (back.scene_id, back.seed, back.wall_height_m) == (
        scene.scene_id,
        scene.seed,
        scene.wall_height_m,
    )


def test_files_named_and_no_temp_left(scene: Scene, tmp_path: Path) -> None:
    """Exactly <name>.glb and <name>.semantic.json are written; nodes are named per instance."""
    path = tmp_path / "h.glb"
    save_scene(scene, path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h.glb", "h.semantic.json"]
    sem = json.loads(semantic_path(path).read_text())
    assert sem["format"] == gltf_io.SEMANTIC_FORMAT
    assert {i["mesh_name"] for i in sem["instances"]} == {
        f"instance_{o.instance_id:04d}" for o in scene.objects
    }
    tscene = trimesh.load(path, force="scene", process=False)
    assert isinstance(tscene, trimesh.Scene)
    assert "structure" in tscene.graph.nodes_geometry
    assert len(tscene.graph.nodes_geometry) == len(scene.objects) + 1


def test_failed_write_keeps_previous_files(
    scene: Scene, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """If writing the JSON fails, the old .glb/.json stay intact and no temp file is left."""
    path = tmp_path / "h.glb"
    save_scene(scene, path)
    before = path.read_bytes(), semantic_path(path).read_bytes()
    real = Path.write_bytes

    def flaky(self: Path, data: bytes) -> int:
        if self.name.startswith(".h.semantic.json"):
            raise OSError("disk full")
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", flaky)
    with pytest.raises(OSError):
        save_scene(generate_house(12), path)
    assert (path.read_bytes(), semantic_path(path).read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h.glb", "h.semantic.json"]


def test_missing_files_raise(scene: Scene, tmp_path: Path) -> None:
    """A missing .glb or missing JSON raises a FsenavError whose one-line message names it."""
    with pytest.raises(FsenavError, match=r"nope\.glb"):
        load_scene(tmp_path / "nope.glb")
    path = tmp_path / "h.glb"
    save_scene(scene, path)
    semantic_path(path).unlink()
    with pytest.raises(SceneFileError, match=r"h\.semantic\.json") as info:
        load_scene(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "bad_json",
    [
        "{not json",
        "[]",
        '{"instances": [{"id": 1, "category": "spaceship", "bbox_min": [0, 0, 0],'
        ' "bbox_max": [1, 1, 1]}]}',
        '{"instances": [{"id": 1}]}',
        '{"instances": [{"id": 1, "category": "chair"}, {"id": 1, "category": "bed"}]}',
        '{"instances": [], "doors": [{"room_a": 0}]}',
    ],
)
def test_malformed_json_raises(scene: Scene, tmp_path: Path, bad_json: str) -> None:
    """Broken JSON, a non-object, an unknown category, a missing field or duplicate ids raise
    SceneFileError naming the JSON file, on one line."""
    path = tmp_path / "h.glb"
    save_scene(scene, path)
    semantic_path(path).write_text(bad_json)
    with pytest.raises(SceneFileError, match=r"h\.semantic\.json") as info:
        load_scene(path)
    assert "\n" not in str(info.value)


def test_malformed_glb_raises(scene: Scene, tmp_path: Path) -> None:
    """A .glb that is not glTF raises SceneFileError naming the .glb."""
    path = tmp_path / "h.glb"
    save_scene(scene, path)
    path.write_bytes(b"definitely not a glb file")
    with pytest.raises(SceneFileError, match=r"h\.glb"):
        load_scene(path)


def test_foreign_glb_import(tmp_path: Path) -> None:
    """A glb made elsewhere (no custom attributes, node transforms, arbitrary names) imports:
    ids from the JSON's mesh_name, aliases canonicalised, bbox computed with the transform applied,
    colour from COLOR_0 or the material, Pattern.FLAT, unclaimed geometry as structure."""
    floor = trimesh.creation.box(extents=(4.0, 0.1, 4.0))
    floor.visual.face_colors = [200, 200, 200, 255]
    sofa = trimesh.creation.box(extents=(2.0, 0.8, 0.9))
    sofa.visual.vertex_colors = np.tile([255, 0, 0, 255], (len(sofa.vertices), 1))
    tv = trimesh.creation.box(extents=(1.0, 0.6, 0.05))
    tscene = trimesh.Scene()
    tscene.add_geometry(floor, geom_name="Floor", node_name="Floor")
    shift = np.eye(4)
    shift[:3, 3] = [1.0, 0.4, -1.0]
    tscene.add_geometry(sofa, geom_name="Sofa.001", node_name="Sofa.001", transform=shift)
    tscene.add_geometry(tv, geom_name="instance_0002", node_name="instance_0002")
    path = tmp_path / "mine.glb"
    path.write_bytes(tscene.export(file_type="glb"))
    semantic_path(path).write_text(
        json.dumps(
            {
                "rooms": [{"id": 0, "type": "living_room", "min_xz": [-2, -2], "max_xz": [2, 2]}],
                "instances": [
                    {"category": "sofa", "mesh_name": "Sofa.001"},
                    {"id": 2, "category": "tv_monitor"},
                ],
            }
        )
    )
    s = load_scene(path)
    assert s.scene_id == "mine" and s.seed == -1
    couch, tv_obj = s.object_by_id(1), s.object_by_id(2)
    assert couch.category == "couch" and tv_obj.category == "tv"
    assert couch.room_id == 0 and tv_obj.room_id == 0
    np.testing.assert_allclose(couch.bbox_min, (0.0, 0.0, -1.45), atol=1e-6)
    np.testing.assert_allclose(couch.bbox_max, (2.0, 0.8, -0.55), atol=1e-6)
    ids = s.mesh.instance_ids
    assert set(np.unique(ids).tolist()) == {STRUCTURE_INSTANCE_ID, 1, 2}
    np.testing.assert_allclose(s.mesh.colors[ids == 1], [[1.0, 0.0, 0.0]] * int((ids == 1).sum()))
    assert np.all(s.mesh.pattern[:, 0] == float(Pattern.FLAT))
    assert s.instance_to_category_ids().tolist() == [0, 2, 6]
