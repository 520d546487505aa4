"""Top-down layers of a house for rendering-free perception (the map-level training env).

:class:`TopDownLayers` rasterises a :class:`~fsenav.sim.scene.Scene`'s triangles onto the
cells of its :class:`~fsenav.sim.navigability.NavGrid`, each NavGrid cell cut into
``subcells x subcells`` layer cells (same origin; row along world ``z``, column along world
``x``):

* ``top_m``: the height of the highest occupant of each cell, metres above the floor (0 for
  bare floor and empty cells): walls reach the ceiling, furniture its own top;
* ``base_m``: the lowest occupied height of the cell (an object's bottom faces count, the
  floor's do not): 0 under anything standing on the floor, a crown's underside under it;
* ``category``: the 1-based category id of that highest occupant (0 for structure, floor and
  nothing);
* ``face_line``: ``(nx, nz, d)`` of the ground-plane line ``nx x + nz z = d`` of the tallest
  vertical face through the cell (NaN where none): where a ray meets the surface exactly;
* ``in_house``: cells with floor under them (the ceiling above them returns depth).

Simplifications (each one is a difference from the rendered frames the mapper sees):

* every occupant is solid from its base to its top: the floor under a table or between chair
  legs is hidden, the gap under a bed is closed;
* structure whose lowest point lies above ``overhead_min_m`` (door lintels, the ceiling) and
  objects lying wholly above it are left out: doorways are open to the ceiling;
* a cell holds one occupant, the tallest: a vase on a table is the vase (category and top),
  and one face, the tallest (a box's corner cell holds one of its two).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from fsenav.sim.navigability import NavGrid
from fsenav.sim.scene import Scene

_VERTICAL_MAX_NORMAL_Y = 0.1
"""A triangle whose unit normal's ``y`` is at most this (in size) is a vertical face."""

_FLAT_MIN_NORMAL_Y = 0.9
"""A triangle whose unit normal's ``y`` is below minus this faces down (a bottom face)."""

_SUBPIXEL_BITS = 4
"""Fixed-point bits of the vertex coordinates handed to OpenCV's rasteriser (as NavGrid)."""


@dataclass(frozen=True, eq=False)
class TopDownLayers:
    """Per-cell occupant height and category of one house, on its NavGrid's cells.

    Attributes:
        origin_x_m: world ``x`` of the corner at column 0 (the NavGrid's).
        origin_z_m: world ``z`` of the corner at row 0.
        cell_m: cell edge, metres (the NavGrid's over ``subcells``).
        top_m: (rows, cols) float32 top of the highest occupant, metres above the floor.
        category: (rows, cols) int32 1-based category id of that occupant (0 = none).
        in_house: (rows, cols) bool cells under the house's roof (its floor).
        ceiling_m: the ceiling height, metres.
        face_line: (3, rows, cols) float32 ``(nx, nz, d)`` of the tallest vertical face's
            ground-plane line ``nx x + nz z = d`` (world metres, unit normal; NaN: none).
        base_m: (rows, cols) float32 lowest occupied height, metres above the floor.
    """

    origin_x_m: float
    origin_z_m: float
    cell_m: float
    top_m: NDArray[np.float32]
    category: NDArray[np.int32]
    in_house: NDArray[np.bool_]
    ceiling_m: float
    face_line: NDArray[np.float32]
    base_m: NDArray[np.float32]

    @classmethod
    def from_scene(
        cls, scene: Scene, navgrid: NavGrid, overhead_min_m: float = 1.38, subcells: int = 1
    ) -> TopDownLayers:
        """Rasterise ``scene`` onto ``navgrid``'s cells.

        Args:
            scene: the house.
            navgrid: its navigable grid (frame and floor).
            overhead_min_m: triangles whose lowest vertex is at least this high are left out
                (the top of the mapper's obstacle band, camera height + 0.5 m).
            subcells: layer cells per NavGrid cell edge (2: 2.5 cm cells on a 5 cm NavGrid).
        """
        mesh = scene.mesh
        tris = mesh.positions[mesh.faces].astype(np.float64)  # (F, 3, 3)
        ymin, ymax = tris[:, :, 1].min(axis=1), tris[:, :, 1].max(axis=1)
        floor_like = ymax <= navgrid.config.floor_max_height_m
        face_instance = mesh.instance_ids[mesh.faces[:, 0]]
        # Structure above the band (lintels, ceiling) is overhead; an object is overhead when
        # all of it is (its top faces stay: a wardrobe's top is what its cells hold).
        overhead = ymin >= overhead_min_m
        low_objects = {o.instance_id for o in scene.objects if o.bbox_min[1] < overhead_min_m}
        is_low_object = np.isin(face_instance, np.fromiter(low_objects, np.int64, len(low_objects)))
        keep = ~floor_like & (~overhead | is_low_object)
        order = np.flatnonzero(keep)[np.argsort(ymax[keep], kind="stable")]
        category_of = scene.instance_to_category_ids()
        shape = (navgrid.shape[0] * subcells, navgrid.shape[1] * subcells)
        top = np.zeros(shape, np.float32)
        category = np.zeros(shape, np.int32)
        scale = float(1 << _SUBPIXEL_BITS)
        cell = navgrid.cell_m / subcells
        u = (tris[..., 0] - navgrid.origin_x_m) / cell - 0.5
        v = (tris[..., 2] - navgrid.origin_z_m) / cell - 0.5
        pts = np.round(np.stack([u, v], axis=-1) * scale).astype(np.int32)
        lines = _face_lines(tris)
        face = np.full((3, *shape), np.nan, np.float32)
        # Ascending tops: the last triangle drawn on a cell is its highest occupant.
        for f in order:
            inst = int(face_instance[f])
            cat = int(category_of[inst]) if 0 <= inst < len(category_of) else 0
            cv2.fillConvexPoly(top, pts[f], float(ymax[f]), cv2.LINE_8, _SUBPIXEL_BITS)
            cv2.fillConvexPoly(category, pts[f], cat, cv2.LINE_8, _SUBPIXEL_BITS)
            if not np.isnan(lines[f, 0]):
                for k in range(3):
                    cv2.fillConvexPoly(
                        face[k], pts[f], float(lines[f, k]), cv2.LINE_8, _SUBPIXEL_BITS
                    )
        # Descending bottoms: the last triangle drawn on a cell is its lowest occupied point
        # (an object's bottom faces, down-facing, count even on the floor; the floor's not).
        down = mesh.normals[mesh.faces[:, 0], 1] < -_FLAT_MIN_NORMAL_Y
        objects = np.fromiter((o.instance_id for o in scene.objects), np.int64, len(scene.objects))
        solid = keep | (down & is_low_object & np.isin(face_instance, objects))
        base = np.zeros(shape, np.float32)
        for f in np.flatnonzero(solid)[np.argsort(-ymin[solid], kind="stable")]:
            cv2.fillConvexPoly(base, pts[f], max(float(ymin[f]), 0.0), cv2.LINE_8, _SUBPIXEL_BITS)
        return cls(
            origin_x_m=navgrid.origin_x_m,
            origin_z_m=navgrid.origin_z_m,
            cell_m=cell,
            top_m=top,
            category=category,
            in_house=np.repeat(np.repeat(navgrid.floor, subcells, axis=0), subcells, axis=1),
            ceiling_m=float(scene.wall_height_m),
            face_line=face,
            base_m=base,
        )

    @functools.cached_property
    def tallest_m(self) -> float:
        """The top of the tallest occupant (the walls'), metres above the floor (computed
        once: the map-level env asks every frame)."""
        return float(self.top_m.max()) if self.top_m.size else 0.0

    @functools.cached_property
    def packed(self) -> NDArray[np.float32]:
        """(rows, cols, 8) float32 each cell's fields side by side: ``top_m``, ``base_m``,
        ``category``, ``in_house``, the face line's ``nx, nz, d`` and a pad (built once). A ray
        of the map-level sweep reads every field of the cells it crosses: one cache line per
        cell, where seven arrays cost seven."""
        rows, cols = self.shape
        out = np.zeros((rows, cols, 8), np.float32)
        out[..., 0] = self.top_m
        out[..., 1] = self.base_m
        out[..., 2] = self.category
        out[..., 3] = self.in_house
        out[..., 4:7] = np.moveaxis(self.face_line, 0, -1)
        return out

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.top_m.shape[0]), int(self.top_m.shape[1]))

    def cells_of(
        self, x_m: NDArray[np.floating], z_m: NDArray[np.floating]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        """Row, column (clipped into the grid) of world points and whether they lie inside."""
        i = np.floor((np.asarray(z_m) - self.origin_z_m) / self.cell_m).astype(np.int64)
        j = np.floor((np.asarray(x_m) - self.origin_x_m) / self.cell_m).astype(np.int64)
        rows, cols = self.shape
        inside = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
        return np.clip(i, 0, rows - 1), np.clip(j, 0, cols - 1), inside


def _face_lines(tris: NDArray[np.float64]) -> NDArray[np.float64]:
    """(F, 3) ground-plane line ``nx x + nz z = d`` of each vertical triangle (NaN otherwise).

    A vertical face projects onto a segment of the ground plane; its line is the one through
    the two projected vertices farthest apart, ``(nx, nz)`` its unit normal.
    """
    normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    size = np.linalg.norm(normal, axis=1)
    vertical = np.abs(normal[:, 1]) <= _VERTICAL_MAX_NORMAL_Y * np.maximum(size, 1e-12)
    xz = tris[:, :, [0, 2]]
    pairs = ((0, 1), (1, 2), (0, 2))
    edges = np.stack([xz[:, b] - xz[:, a] for a, b in pairs], axis=1)  # (F, 3, 2)
    longest = np.argmax(np.linalg.norm(edges, axis=2), axis=1)
    e = edges[np.arange(len(tris)), longest]
    length = np.linalg.norm(e, axis=1)
    ok = vertical & (size > 0) & (length > 1e-9)
    n = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.maximum(length, 1e-12)[:, None]
    d = np.einsum("fi,fi->f", n, xz[:, 0])
    out = np.full((len(tris), 3), np.nan)
    out[ok] = np.column_stack([n, d])[ok]
    return out
