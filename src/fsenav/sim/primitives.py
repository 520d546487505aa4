"""Mesh builders for the primitive solids that furniture and structure are made of.

Each builder returns a :class:`~fsenav.sim.scene.SceneMesh` with flat-shaded faces (vertices
are not shared between faces, so normals stay crisp) and one appearance for the whole solid.

Why not ``trimesh.creation``: its solids share vertices between faces (a box is 8 vertices and
12 triangles, 3 of its 6 faces split along the other diagonal; a cylinder's axis is ``z``, its
rim vertices shared by side and caps), while a :class:`SceneMesh` needs each face's own
vertices to carry its flat normal, appearance and instance id. Unsharing and regrouping
trimesh's triangles into these quads would take more code than building them, and would
reorder every house mesh (the simulator's scenes must stay seed-for-seed identical).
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


def quads_mesh(
    quads: NDArray[np.floating],
    normals: NDArray[np.floating],
    colors: NDArray[np.floating],
    colors2: NDArray[np.floating],
    pattern: NDArray[np.floating],
    instance_ids: NDArray[np.integer],
) -> SceneMesh:
    """Many flat quads with one appearance and instance id each, built in one vectorised pass.

    Args:
        quads: (Q, 4, 3) corners in metres; any winding: corners are reordered so that they run
            counter-clockwise seen from the side ``normals`` points to.
        normals: (Q, 3) unit outward normals.
        colors: (Q, 3) base colours, linear RGB in [0, 1].
        colors2: (Q, 3) second pattern colours.
        pattern: (Q, 2) ``[Pattern kind, pattern scale in metres]``.
        instance_ids: (Q,) instance id of each quad.
    """
    q = np.asarray(quads, np.float32).reshape(-1, 4, 3).copy()
    nrm = np.asarray(normals, np.float32).reshape(-1, 3)
    cross = np.cross(q[:, 1] - q[:, 0], q[:, 3] - q[:, 0])
    flip = np.einsum("ij,ij->i", cross, nrm) < 0
    q[flip] = q[flip][:, ::-1]
    n_quads = len(q)
    base = np.arange(n_quads, dtype=np.int32)[:, None] * 4
    faces = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]], axis=1).reshape(-1, 3)

    def per_vertex(a: NDArray[np.floating] | NDArray[np.integer], dtype: type) -> NDArray:
        arr: NDArray = np.asarray(a, dtype)
        return np.repeat(arr.reshape(n_quads, -1), 4, axis=0).reshape(n_quads * 4, -1)

    return SceneMesh(
        positions=q.reshape(-1, 3),
        normals=per_vertex(nrm, np.float32),
        colors=per_vertex(colors, np.float32),
        colors2=per_vertex(colors2, np.float32),
        pattern=per_vertex(pattern, np.float32),
        instance_ids=per_vertex(instance_ids, np.int32).reshape(-1),
        faces=faces.astype(np.int32),
    )


_CUBE_CORNERS = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)], np.float32)
_CUBE_QUADS = np.array(list(_BOX_FACES.values()), np.int64)
_CUBE_NORMALS = np.array(list(_BOX_FACES.keys()), np.float32)


def boxes_mesh(
    min_xyz: NDArray[np.floating],
    max_xyz: NDArray[np.floating],
    colors: NDArray[np.floating],
    colors2: NDArray[np.floating],
    pattern: NDArray[np.floating],
    instance_ids: NDArray[np.integer],
) -> SceneMesh:
    """B axis-aligned boxes in one vectorised pass (the batch form of :func:`box`).

    Args:
        min_xyz: (B, 3) lower corners, metres.
        max_xyz: (B, 3) upper corners, metres; every extent must be positive.
        colors: (B, 3) base colours; colors2: (B, 3) second colours.
        pattern: (B, 2) ``[Pattern kind, scale m]``; instance_ids: (B,).
    """
    lo = np.asarray(min_xyz, np.float32).reshape(-1, 3)
    hi = np.asarray(max_xyz, np.float32).reshape(-1, 3)
    if np.any(hi <= lo):
        raise ValueError("boxes_mesh: a box has non-positive extent")
    corners = lo[:, None, :] + _CUBE_CORNERS[None] * (hi - lo)[:, None, :]  # (B, 8, 3)
    quads = corners[:, _CUBE_QUADS]  # (B, 6, 4, 3)
    n_boxes = len(lo)

    def per_face(a: NDArray[np.floating] | NDArray[np.integer]) -> NDArray:
        arr = np.asarray(a)
        return np.repeat(arr.reshape(n_boxes, -1), 6, axis=0)

    return quads_mesh(
        quads.reshape(-1, 4, 3),
        np.tile(_CUBE_NORMALS, (n_boxes, 1)),
        per_face(colors),
        per_face(colors2),
        per_face(pattern),
        per_face(instance_ids).reshape(-1),
    )


def cylinders_mesh(
    center_xz: NDArray[np.floating],
    radius_m: NDArray[np.floating],
    y_range: NDArray[np.floating],
    colors: NDArray[np.floating],
    colors2: NDArray[np.floating],
    pattern: NDArray[np.floating],
    instance_ids: NDArray[np.integer],
    segments: int = 12,
) -> SceneMesh:
    """C vertical cylinders in one vectorised pass (the batch form of :func:`cylinder`).

    With ``segments`` a multiple of 4 the polygon touches its axis-aligned bounding square, so a
    cylinder's bounding box is exactly ``center -/+ radius``.

    Args:
        center_xz: (C, 2) axis positions, metres.
        radius_m: (C,) radii, metres.
        y_range: (C, 2) ``[y_min, y_max]``, metres.
        colors, colors2: (C, 3); pattern: (C, 2); instance_ids: (C,).
        segments: sides per cylinder.
    """
    cxz = np.asarray(center_xz, np.float64).reshape(-1, 2)
    r = np.asarray(radius_m, np.float64).reshape(-1)
    yr = np.asarray(y_range, np.float64).reshape(-1, 2)
    if np.any(r <= 0) or np.any(yr[:, 1] <= yr[:, 0]):
        raise ValueError("cylinders_mesh needs positive radii and heights")
    n_cyl, s = len(cxz), segments
    ang = np.linspace(0.0, 2.0 * np.pi, s + 1)
    xs = cxz[:, :1] + r[:, None] * np.cos(ang)[None]  # (C, S+1)
    zs = cxz[:, 1:] + r[:, None] * np.sin(ang)[None]
    p_bot = np.stack([xs, np.broadcast_to(yr[:, :1], xs.shape), zs], axis=-1)  # (C, S+1, 3)
    p_top = np.stack([xs, np.broadcast_to(yr[:, 1:], xs.shape), zs], axis=-1)
    side = np.stack([p_bot[:, :-1], p_bot[:, 1:], p_top[:, 1:], p_top[:, :-1]], axis=2)
    mid = 0.5 * (ang[:-1] + ang[1:])
    side_n = np.stack([np.cos(mid), np.zeros(s), np.sin(mid)], axis=1)

    def rep(a: NDArray[np.floating] | NDArray[np.integer], k: int) -> NDArray:
        arr = np.asarray(a)
        return np.repeat(arr.reshape(n_cyl, -1), k, axis=0)

    sides = quads_mesh(
        side.reshape(-1, 4, 3),
        np.tile(side_n, (n_cyl, 1)),
        rep(colors, s),
        rep(colors2, s),
        rep(pattern, s),
        rep(instance_ids, s).reshape(-1),
    )
    # Caps: per cylinder and cap, one centre vertex then S rim vertices; a fan of S triangles.
    # Angle grows from +x towards +z, which is clockwise seen from above (+y), so the top fan
    # runs (centre, next, this) and the bottom fan (centre, this, next).
    centre_top = np.stack([cxz[:, 0], yr[:, 1], cxz[:, 1]], axis=-1)[:, None]
    centre_bot = np.stack([cxz[:, 0], yr[:, 0], cxz[:, 1]], axis=-1)[:, None]
    cap_pos = np.concatenate(
        [
            np.concatenate([centre_top, p_top[:, :-1]], axis=1),
            np.concatenate([centre_bot, p_bot[:, :-1]], axis=1),
        ],
        axis=0,
    )  # (2C, S+1, 3): tops first, then bottoms
    i = np.arange(s, dtype=np.int32)
    j = (i + 1) % s
    fan_top = np.stack([np.zeros(s, np.int32), j + 1, i + 1], axis=1)
    fan_bot = fan_top[:, [0, 2, 1]]
    offsets = np.arange(2 * n_cyl, dtype=np.int32)[:, None, None] * (s + 1)
    fans = np.concatenate(
        [np.broadcast_to(fan_top, (n_cyl, s, 3)), np.broadcast_to(fan_bot, (n_cyl, s, 3))]
    )
    cap_normals = np.concatenate(
        [
            np.tile([0.0, 1.0, 0.0], (n_cyl * (s + 1), 1)),
            np.tile([0.0, -1.0, 0.0], (n_cyl * (s + 1), 1)),
        ]
    )

    def cap_attr(a: NDArray[np.floating] | NDArray[np.integer]) -> NDArray:
        arr = rep(a, s + 1)
        return np.concatenate([arr, arr])

    caps = SceneMesh(
        positions=cap_pos.reshape(-1, 3).astype(np.float32),
        normals=cap_normals.astype(np.float32),
        colors=cap_attr(colors).astype(np.float32),
        colors2=cap_attr(colors2).astype(np.float32),
        pattern=cap_attr(pattern).astype(np.float32),
        instance_ids=cap_attr(instance_ids).reshape(-1).astype(np.int32),
        faces=(fans + offsets).reshape(-1, 3).astype(np.int32),
    )
    return SceneMesh.concatenate([sides, caps])
