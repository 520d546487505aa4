"""Mesh builders for the primitive solids that furniture and structure are made of.

Each builder returns a :class:`~fsenav.sim.scene.SceneMesh` with flat-shaded faces (vertices
are not shared between faces, so normals stay crisp) and one appearance for the whole solid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fsenav.sim.scene import Pattern, SceneMesh


@dataclass(frozen=True)
class Appearance:
    """How a solid looks: base colour, pattern colour, pattern kind and scale (metres)."""

    color: tuple[float, float, float]
    color2: tuple[float, float, float] | None = None
    pattern: Pattern = Pattern.FLAT
    pattern_scale_m: float = 0.5


def _mesh_from_quads(
    quads: NDArray[np.float32],
    normals: NDArray[np.float32],
    look: Appearance,
    instance_id: int,
) -> SceneMesh:
    """Build a mesh from (Q, 4, 3) quads (corners CCW seen from outside) and (Q, 3) normals."""
    q = len(quads)
    positions = quads.reshape(-1, 3).astype(np.float32)
    vert_normals = np.repeat(normals.astype(np.float32), 4, axis=0)
    base = np.arange(q, dtype=np.int32)[:, None] * 4
    faces = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]], axis=1).reshape(-1, 3)
    n = len(positions)
    c2 = look.color2 if look.color2 is not None else look.color
    return SceneMesh(
        positions=positions,
        normals=vert_normals,
        colors=np.tile(np.asarray(look.color, np.float32), (n, 1)),
        colors2=np.tile(np.asarray(c2, np.float32), (n, 1)),
        pattern=np.tile(
            np.asarray([float(look.pattern), look.pattern_scale_m], np.float32), (n, 1)
        ),
        instance_ids=np.full(n, instance_id, dtype=np.int32),
        faces=faces.astype(np.int32),
    )


_BOX_FACES = {
    # normal: the 4 corner indices of the unit cube (bit 0 = x, bit 1 = y, bit 2 = z),
    # counter-clockwise seen from outside.
    (1, 0, 0): (1, 3, 7, 5),
    (-1, 0, 0): (0, 4, 6, 2),
    (0, 1, 0): (2, 6, 7, 3),
    (0, -1, 0): (0, 1, 5, 4),
    (0, 0, 1): (4, 5, 7, 6),
    (0, 0, -1): (0, 2, 3, 1),
}


def box(
    min_xyz: tuple[float, float, float] | NDArray[np.floating],
    max_xyz: tuple[float, float, float] | NDArray[np.floating],
    look: Appearance,
    instance_id: int = 0,
    skip_faces: tuple[tuple[int, int, int], ...] = (),
) -> SceneMesh:
    """An axis-aligned box from ``min_xyz`` to ``max_xyz`` (metres).

    ``skip_faces`` lists outward normals of faces to leave out (e.g. ``(0, -1, 0)`` for a box
    standing on the floor, whose bottom is never seen).
    """
    lo = np.asarray(min_xyz, np.float32)
    hi = np.asarray(max_xyz, np.float32)
    if np.any(hi <= lo):
        raise ValueError(f"box has non-positive extent: min {lo.tolist()} max {hi.tolist()}")
    corners = np.array(
        [[(hi if (i >> k) & 1 else lo)[k] for k in range(3)] for i in range(8)], np.float32
    )
    quads, normals = [], []
    for normal, idx in _BOX_FACES.items():
        if normal in skip_faces:
            continue
        quads.append(corners[list(idx)])
        normals.append(normal)
    return _mesh_from_quads(np.asarray(quads), np.asarray(normals, np.float32), look, instance_id)


def cylinder(
    center_xz: tuple[float, float],
    radius_m: float,
    y_min: float,
    y_max: float,
    look: Appearance,
    instance_id: int = 0,
    segments: int = 12,
) -> SceneMesh:
    """A vertical cylinder (side and both caps) approximated by ``segments`` flat sides."""
    if radius_m <= 0 or y_max <= y_min:
        raise ValueError("cylinder needs a positive radius and height")
    ang = np.linspace(0.0, 2.0 * np.pi, segments + 1, dtype=np.float64)
    cx, cz = center_xz
    xs = cx + radius_m * np.cos(ang)
    zs = cz + radius_m * np.sin(ang)
    quads, normals = [], []
    for i in range(segments):
        a, b = i, i + 1
        # Side quad counter-clockwise from outside: angle grows from +x towards +z, which seen
        # from outside runs clockwise, so walk b -> a at the bottom.
        quads.append(
            [
                [xs[b], y_min, zs[b]],
                [xs[a], y_min, zs[a]],
                [xs[a], y_max, zs[a]],
                [xs[b], y_max, zs[b]],
            ]
        )
        mid = 0.5 * (ang[a] + ang[b])
        normals.append([np.cos(mid), 0.0, np.sin(mid)])
    side = _mesh_from_quads(
        np.asarray(quads, np.float32), np.asarray(normals, np.float32), look, instance_id
    )
    caps = [side]
    for y, up in ((y_max, 1.0), (y_min, -1.0)):
        centre = np.array([[cx, y, cz]], np.float32)
        rim = np.stack([xs[:-1], np.full(segments, y), zs[:-1]], axis=1).astype(np.float32)
        positions = np.concatenate([centre, rim])
        rim_i = np.arange(segments, dtype=np.int32)
        rim_j = (rim_i + 1) % segments
        # Top cap seen from above (+y) is counter-clockwise when angle decreases in x-z.
        faces = np.stack([np.zeros(segments, np.int32), rim_j + 1, rim_i + 1], axis=1)
        if up < 0:
            faces = faces[:, [0, 2, 1]]
        n = len(positions)
        c2 = look.color2 if look.color2 is not None else look.color
        caps.append(
            SceneMesh(
                positions=positions,
                normals=np.tile(np.array([0.0, up, 0.0], np.float32), (n, 1)),
                colors=np.tile(np.asarray(look.color, np.float32), (n, 1)),
                colors2=np.tile(np.asarray(c2, np.float32), (n, 1)),
                pattern=np.tile(
                    np.asarray([float(look.pattern), look.pattern_scale_m], np.float32), (n, 1)
                ),
                instance_ids=np.full(n, instance_id, np.int32),
                faces=faces.astype(np.int32),
            )
        )
    return SceneMesh.concatenate(caps)
