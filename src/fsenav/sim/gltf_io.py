"""Scenes back and forthm glTF binary (``.glb``) plus a semantic annotation JSON.

``save_scene(scene, Path("d/house_000007.glb"))`` writes two files side by side:

* ``d/house_000007.glb``: one glTF mesh node per instance, named ``structure`` (instance 0:
  walls, floors, ceilings, decor) or ``instance_0007`` (object instances). Positions and normals
  are in the world frame (glTF's y-up, metres; x right, z backwards). Each primitive carries the
  standard ``COLOR_0`` (uint8 RGBA, for other viewers) and fsenav's exact per-vertex appearance
  as custom attributes: ``_COLOR`` and ``_COLOR2`` (float32 RGB) and ``_PATTERN`` (float32
  ``[Pattern kind, scale m]``).
* ``d/house_000007.semantic.json``: the semantics (schema below).

Both are written atomically (temp file in the same folder, then ``os.replace``).

Bringing your own scene: any ``.glb`` works. Custom attributes are optional: without them the
colour comes from ``COLOR_0``, else from the texture sampled at the vertices, else from the
material's base colour, and the pattern is :attr:`Pattern.FLAT`. Node transforms are applied.
Geometry that no instance claims is structure (instance 0).

Semantic JSON schema (``format`` ``"fsenav.semantic/1"``; only ``instances`` is required)::

    {
      "format": "fsenav.semantic/1",
      "scene_id": "house_000007",            # default: the .glb file's stem
      "seed": 7,                             # default -1 (not generated)
      "wall_height_m": 2.7,                  # default: the mesh's top
      "lighting": {"direction": [x, y, z], "color": [r, g, b], "intensity": 0.75, "ambient": 0.35},
      "rooms": [{"id": 0, "type": "bedroom", "min_xz": [x, z], "max_xz": [x, z]}],
      "doors": [{"room_a": 0, "room_b": 1, "center_xz": [x, z], "width_m": 0.9, "axis": "x"}],
      "instances": [
        {
          "id": 7,                           # >= 1; default: position in the list + 1
          "category": "chair",               # fsenav name or Habitat alias ("sofa", "tv_monitor")
          "room": 2,                         # default: the room holding the bbox centre, else -1
          "bbox_min": [x, y, z],             # default: computed from the instance's geometry
          "bbox_max": [x, y, z],
          "front_xz": [x, z],                # optional: the direction the front faces
          "mesh_name": "Chair.003"           # or "node"; a name or a list of glTF node/mesh
        }                                    # names; default: nodes named "instance_0007"
      ],
      "floors": {                            # optional: a house with several storeys
        "heights_m": [0.0, 2.9],             # each storey's floor height, ground first
        "stairs": [{"lower_floor": 0, "shape": "straight", "width_m": 1.0,
                    "lower": FLIGHT, "landing": [x0, z0, x1, z1], "upper": FLIGHT}]
      }                                      # FLIGHT: {"rect": [x0, z0, x1, z1], "direction":
    }                                        #   "+x", "base_y_m", "riser_m", "tread_m", "treads"}

Rooms and doors then carry ``"floor"`` (default 0). Loading checks the storeys
(:func:`fsenav.sim.floors.validate_floors`): storeys that overlap or stairs that do not reach
the floors they join are refused with a one-line error naming the storey.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from fsenav.core.categories import canonical_category
from fsenav.core.errors import FsenavError
from fsenav.io.atomic import atomic_path
from fsenav.sim.floors import validate_floors
from fsenav.sim.scene import (
    DIRECTIONS,
    STRUCTURE_INSTANCE_ID,
    Door,
    Flight,
    Lighting,
    ObjectInstance,
    Pattern,
    Rect,
    Room,
    Scene,
    SceneMesh,
    Staircase,
)

SEMANTIC_FORMAT = "fsenav.semantic/1"
STRUCTURE_NODE = "structure"
_INSTANCE_NAME = re.compile(r"^instance_(\d+)$")
_DEFAULT_COLOR = (0.7, 0.7, 0.7)


class SceneFileError(FsenavError):
    """A scene file (``.glb`` or its semantic JSON) is missing or malformed."""


def semantic_path(glb_path: Path) -> Path:
    """The semantic JSON beside a ``.glb``: ``a/b.glb`` -> ``a/b.semantic.json``."""
    return glb_path.with_name(glb_path.stem + ".semantic.json")


def instance_node_name(instance_id: int) -> str:
    """glTF node name of an instance: ``structure`` for 0, else ``instance_0007``."""
    return STRUCTURE_NODE if instance_id == STRUCTURE_INSTANCE_ID else f"instance_{instance_id:04d}"


# --------------------------------------------------------------------------------------------
# Saving
# --------------------------------------------------------------------------------------------


def _split_by_instance(mesh: SceneMesh) -> list[tuple[int, NDArray[np.int64], NDArray[np.int32]]]:
    """``(instance_id, vertex indices, local faces)`` per instance; a face goes with its first
    vertex's instance (faces never mix instances in fsenav meshes)."""
    face_ids = mesh.instance_ids[mesh.faces[:, 0]]
    out = []
    for iid in np.unique(mesh.instance_ids):
        verts = np.flatnonzero(mesh.instance_ids == iid)
        local = np.full(mesh.num_vertices, -1, np.int64)
        local[verts] = np.arange(len(verts))
        faces = local[mesh.faces[face_ids == iid]]
        if faces.size and faces.min() < 0:
            raise ValueError(f"a face of instance {iid} uses vertices of another instance")
        out.append((int(iid), verts, faces.astype(np.int32)))
    return out


def _trimesh_of(
    mesh: SceneMesh, verts: NDArray[np.int64], faces: NDArray[np.int32]
) -> trimesh.Trimesh:
    colors = mesh.colors[verts]
    rgba = np.concatenate(
        [np.clip(np.round(colors * 255), 0, 255), np.full((len(verts), 1), 255)], axis=1
    ).astype(np.uint8)
    tm = trimesh.Trimesh(
        vertices=mesh.positions[verts],
        faces=faces,
        vertex_normals=mesh.normals[verts],
        vertex_colors=rgba,
        process=False,
        validate=False,
    )
    tm.vertex_attributes["_COLOR"] = colors.astype(np.float32)
    tm.vertex_attributes["_COLOR2"] = mesh.colors2[verts].astype(np.float32)
    tm.vertex_attributes["_PATTERN"] = mesh.pattern[verts].astype(np.float32)
    return tm


def glb_bytes(mesh: SceneMesh) -> bytes:
    """The ``.glb`` encoding of a mesh, one node per instance id."""
    tscene = trimesh.Scene()
    for iid, verts, faces in _split_by_instance(mesh):
        name = instance_node_name(iid)
        tscene.add_geometry(_trimesh_of(mesh, verts, faces), geom_name=name, node_name=name)
    data = tscene.export(file_type="glb", include_normals=True)
    return bytes(data)


def semantic_dict(scene: Scene) -> dict[str, Any]:
    """The semantic JSON content of a scene (see the module docstring)."""
    lt = scene.lighting
    return {
        "format": SEMANTIC_FORMAT,
        "scene_id": scene.scene_id,
        "seed": scene.seed,
        "wall_height_m": scene.wall_height_m,
        "lighting": {
            "direction": list(lt.direction),
            "color": list(lt.color),
            "intensity": lt.intensity,
            "ambient": lt.ambient,
        },
        "rooms": [
            {
                "id": r.room_id,
                "type": r.room_type,
                "min_xz": list(r.min_xz),
                "max_xz": list(r.max_xz),
                **({"floor": r.floor} if r.floor else {}),
            }
            for r in scene.rooms
        ],
        "doors": [
            {
                "room_a": d.room_a,
                "room_b": d.room_b,
                "center_xz": list(d.center_xz),
                "width_m": d.width_m,
                "axis": d.axis,
                **({"floor": d.floor} if d.floor else {}),
            }
            for d in scene.doors
        ],
        "instances": [_instance_dict(o) for o in scene.objects],
        **_floors_dict(scene),
    }


def _instance_dict(o: ObjectInstance) -> dict[str, Any]:
    d: dict[str, Any] = {
        "id": o.instance_id,
        "category": o.category,
        "room": o.room_id,
        "bbox_min": list(o.bbox_min),
        "bbox_max": list(o.bbox_max),
        "mesh_name": instance_node_name(o.instance_id),
    }
    if o.front_xz is not None:
        d["front_xz"] = list(o.front_xz)
    return d


def save_scene(scene: Scene, glb_path: Path) -> None:
    """Write ``<name>.glb`` and ``<name>.semantic.json`` atomically.

    Args:
        scene: the scene; its mesh faces must not mix instances.
        glb_path: destination ``.glb``; its folder must exist.
    """
    glb_path = Path(glb_path)
    json_path = semantic_path(glb_path)
    glb_data = glb_bytes(scene.mesh)
    json_data = (json.dumps(semantic_dict(scene), indent=1) + "\n").encode()
    # Both files are complete before either is renamed into place.
    with atomic_path(glb_path, ".glb") as tmp_glb, atomic_path(json_path, ".json") as tmp_json:
        tmp_glb.write_bytes(glb_data)
        tmp_json.write_bytes(json_data)


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


def load_scene(glb_path: Path) -> Scene:
    """Read a scene written by :func:`save_scene` or brought from elsewhere (see module doc).

    Raises:
        SceneFileError: a file is missing, unreadable, or does not follow the schema; the
            message names the file.
    """
    glb_path = Path(glb_path)
    json_path = semantic_path(glb_path)
    for p in (glb_path, json_path):
        if not p.is_file():
            raise SceneFileError(f"{p}: no such file (a scene needs both .glb and .semantic.json)")
    try:
        sem = json.loads(json_path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SceneFileError(f"{json_path}: not valid JSON ({e})") from None
    try:
        return _scene_from(glb_path, sem)
    except SceneFileError:
        raise
    except FsenavError as e:
        raise SceneFileError(f"{json_path}: {e}") from None
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise SceneFileError(
            f"{json_path}: malformed semantic annotation ({type(e).__name__}: {e})"
        ) from None


def _scene_from(glb_path: Path, sem: Any) -> Scene:
    if not isinstance(sem, dict) or not isinstance(sem.get("instances"), list):
        raise SceneFileError(
            f"{semantic_path(glb_path)}: expected an object with an 'instances' list"
        )
    raw = [i for i in sem["instances"]]
    ids = [int(inst.get("id", k + 1)) for k, inst in enumerate(raw)]
    if len(set(ids)) != len(ids) or min(ids, default=1) < 1:
        raise ValueError("instance ids must be unique and >= 1")
    names: dict[str, int] = {}
    for iid, inst in zip(ids, raw, strict=True):
        given = inst.get("mesh_name", inst.get("node"))
        for name in [given] if isinstance(given, str) else list(given or []):
            names[str(name)] = iid
    mesh = _read_glb(glb_path, names)
    rooms = tuple(
        Room(
            int(r["id"]),
            str(r["type"]),
            _pair(r["min_xz"]),
            _pair(r["max_xz"]),
            int(r.get("floor", 0)),
        )
        for r in sem.get("rooms", [])
    )
    objects = tuple(
        _instance_from(iid, inst, mesh, rooms) for iid, inst in zip(ids, raw, strict=True)
    )
    top = float(mesh.positions[:, 1].max()) if mesh.num_vertices else 2.7
    floors = sem.get("floors") or {}
    heights = tuple(float(h) for h in floors.get("heights_m", [0.0]))
    scene = Scene(
        scene_id=str(sem.get("scene_id", glb_path.stem)),
        mesh=mesh,
        rooms=rooms,
        doors=tuple(_door_from(d) for d in sem.get("doors", [])),
        objects=objects,
        lighting=_lighting_from(sem.get("lighting")),
        wall_height_m=float(sem.get("wall_height_m", top)),
        seed=int(sem.get("seed", -1)),
        floor_heights_m=heights,
        stairs=tuple(_stair_from(d) for d in floors.get("stairs", [])),
    )
    validate_floors(scene)
    return scene


def _pair(v: Any) -> tuple[float, float]:
    a, b = v
    return (float(a), float(b))


def _triple(v: Any) -> tuple[float, float, float]:
    a, b, c = v
    return (float(a), float(b), float(c))


def _door_from(d: dict[str, Any]) -> Door:
    axis = str(d["axis"])
    if axis not in ("x", "z"):
        raise ValueError(f"door axis must be 'x' or 'z', got {axis!r}")
    return Door(
        int(d["room_a"]),
        int(d["room_b"]),
        _pair(d["center_xz"]),
        float(d["width_m"]),
        axis,
        int(d.get("floor", 0)),
    )


def _rect(v: Any) -> Rect:
    a, b, c, e = v
    return (float(a), float(b), float(c), float(e))


def _flight_from(d: dict[str, Any]) -> Flight:
    direction = str(d["direction"])
    if direction not in DIRECTIONS:
        raise ValueError(f"flight direction must be one of {', '.join(DIRECTIONS)}")
    return Flight(
        _rect(d["rect"]),
        direction,
        float(d["base_y_m"]),
        float(d["riser_m"]),
        float(d["tread_m"]),
        int(d["treads"]),
    )


def _stair_from(d: dict[str, Any]) -> Staircase:
    return Staircase(
        int(d["lower_floor"]),
        str(d["shape"]),
        _flight_from(d["lower"]),
        _rect(d["landing"]),
        _flight_from(d["upper"]),
        float(d["width_m"]),
    )


def _flight_dict(f: Flight) -> dict[str, Any]:
    return {
        "rect": list(f.rect),
        "direction": f.direction,
        "base_y_m": f.base_y_m,
        "riser_m": f.riser_m,
        "tread_m": f.tread_m,
        "treads": f.treads,
    }


def _floors_dict(scene: Scene) -> dict[str, Any]:
    """The ``floors`` entry of a scene with several storeys (nothing for one)."""
    if scene.num_floors == 1 and not scene.stairs:
        return {}
    return {
        "floors": {
            "heights_m": list(scene.floor_heights_m),
            "stairs": [
                {
                    "lower_floor": s.lower_floor,
                    "shape": s.shape,
                    "width_m": s.width_m,
                    "lower": _flight_dict(s.lower),
                    "landing": list(s.landing),
                    "upper": _flight_dict(s.upper),
                }
                for s in scene.stairs
            ],
        }
    }


def _lighting_from(d: dict[str, Any] | None) -> Lighting:
    if d is None:
        return Lighting()
    base = Lighting()
    return Lighting(
        direction=_triple(d.get("direction", base.direction)),
        color=_triple(d.get("color", base.color)),
        intensity=float(d.get("intensity", base.intensity)),
        ambient=float(d.get("ambient", base.ambient)),
    )


def _instance_from(
    iid: int, inst: dict[str, Any], mesh: SceneMesh, rooms: tuple[Room, ...]
) -> ObjectInstance:
    category = canonical_category(str(inst["category"]))
    if "bbox_min" in inst and "bbox_max" in inst:
        lo, hi = _triple(inst["bbox_min"]), _triple(inst["bbox_max"])
    else:
        pts = mesh.positions[mesh.instance_ids == iid]
        if not len(pts):
            raise ValueError(f"instance {iid} has no bbox and no geometry in the .glb")
        lo, hi = _triple(pts.min(axis=0).astype(float)), _triple(pts.max(axis=0).astype(float))
    if "room" in inst:
        room = int(inst["room"])
    else:
        cx, cz = 0.5 * (lo[0] + hi[0]), 0.5 * (lo[2] + hi[2])
        room = next((r.room_id for r in rooms if r.contains_xz(cx, cz)), -1)
    front = _pair(inst["front_xz"]) if "front_xz" in inst else None
    return ObjectInstance(iid, category, room, lo, hi, front)


def _read_glb(glb_path: Path, names: dict[str, int]) -> SceneMesh:
    try:
        tscene = trimesh.load(
            io.BytesIO(glb_path.read_bytes()), file_type="glb", force="scene", process=False
        )
    except Exception as e:  # trimesh raises many kinds on a broken file
        raise SceneFileError(
            f"{glb_path}: not a readable glTF binary ({type(e).__name__}: {e})"
        ) from None
    if not isinstance(tscene, trimesh.Scene):
        raise SceneFileError(f"{glb_path}: expected a glTF scene")
    parts: list[tuple[int, SceneMesh]] = []
    for node in tscene.graph.nodes_geometry:
        transform, geom_name = tscene.graph[node]
        geom = tscene.geometry[geom_name]
        if not isinstance(geom, trimesh.Trimesh) or not len(geom.faces):
            continue
        iid = _node_instance(str(node), str(geom_name), names)
        parts.append((iid, _scene_mesh_of(geom, np.asarray(transform, np.float64), iid)))
    parts.sort(key=lambda p: p[0])  # stable: structure first, then instances by id
    return SceneMesh.concatenate([m for _, m in parts])


def _node_instance(node: str, geom_name: str, names: dict[str, int]) -> int:
    for name in (node, geom_name):
        if name in names:
            return names[name]
    for name in (node, geom_name):
        m = _INSTANCE_NAME.match(name)
        if m:
            return int(m.group(1))
    return STRUCTURE_INSTANCE_ID


def _attribute(
    attrs: dict[str, Any], key: str, shape: tuple[int, int]
) -> NDArray[np.float32] | None:
    """A custom vertex attribute as float32 if present with the expected shape, else None."""
    value = attrs.get(key)
    if value is None:
        return None
    arr = np.asarray(value, np.float32)
    return arr if arr.shape == shape else None


def _vertex_colors(geom: trimesh.Trimesh) -> NDArray[np.float32]:
    """Base colour per vertex: ``_COLOR``, else COLOR_0, else texture, else material colour."""
    n = len(geom.vertices)
    attrs: dict[str, Any] = dict(geom.vertex_attributes)
    exact = _attribute(attrs, "_COLOR", (n, 3))
    if exact is not None:
        return exact
    visual: Any = geom.visual
    if visual is None:
        return np.tile(np.asarray(_DEFAULT_COLOR, np.float32), (n, 1))
    if visual.kind == "vertex":
        return (np.asarray(visual.vertex_colors)[:, :3] / 255.0).astype(np.float32)
    if visual.kind == "texture":
        try:
            return (np.asarray(visual.to_color().vertex_colors)[:, :3] / 255.0).astype(np.float32)
        except Exception:  # no UVs or no image: fall back to the material's colour
            pass
    color = _DEFAULT_COLOR
    material = getattr(visual, "material", None)
    main = getattr(material, "main_color", None)
    if main is not None:
        color = tuple(float(c) / 255.0 for c in np.asarray(main)[:3])  # type: ignore[assignment]
    return np.tile(np.asarray(color, np.float32), (n, 1))


def _scene_mesh_of(geom: trimesh.Trimesh, transform: NDArray[np.float64], iid: int) -> SceneMesh:
    n = len(geom.vertices)
    verts = np.asarray(geom.vertices, np.float64)
    normals = np.asarray(geom.vertex_normals, np.float64)
    if not np.allclose(transform, np.eye(4)):
        verts = verts @ transform[:3, :3].T + transform[:3, 3]
        normals = normals @ np.linalg.inv(transform[:3, :3])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    colors = _vertex_colors(geom)
    attrs: dict[str, Any] = dict(geom.vertex_attributes)
    colors2 = _attribute(attrs, "_COLOR2", (n, 3))
    if colors2 is None:
        colors2 = colors
    pattern = _attribute(attrs, "_PATTERN", (n, 2))
    if pattern is None:
        pattern = np.tile(np.asarray([float(Pattern.FLAT), 0.5], np.float32), (n, 1))
    return SceneMesh(
        positions=verts.astype(np.float32),
        normals=normals.astype(np.float32),
        colors=colors,
        colors2=colors2,
        pattern=pattern,
        instance_ids=np.full(n, iid, np.int32),
        faces=np.asarray(geom.faces, np.int32),
    )
