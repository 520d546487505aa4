"""Primitive solids have outward normals, consistent winding and the extents asked for."""

import numpy as np
import pytest

from fsenav.sim.primitives import Appearance, box, cylinder
from fsenav.sim.scene import SceneMesh

LOOK = Appearance(color=(0.5, 0.4, 0.3))


def _face_normals(mesh: SceneMesh) -> np.ndarray:
    p = mesh.positions[mesh.faces]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


@pytest.mark.parametrize("solid", ["box", "cylinder"])
def test_winding_agrees_with_normals(solid: str) -> None:
    """Every triangle's geometric normal (counter-clockwise winding) equals its stored normal."""
    mesh = (
        box((0, 0, 0), (1, 2, 3), LOOK, 7)
        if solid == "box"
        else cylinder((0.0, 0.0), 0.5, 0.0, 1.0, LOOK, 7)
    )
    geometric = _face_normals(mesh)
    stored = mesh.normals[mesh.faces[:, 0]]
    assert np.all(np.sum(geometric * stored, axis=1) > 0.9)
    assert set(mesh.instance_ids.tolist()) == {7}


def test_box_extent_and_skipped_bottom() -> None:
    """A box spans exactly its corners; skipping the bottom leaves 5 faces (10 triangles)."""
    mesh = box((1, 0, 2), (2, 0.5, 4), LOOK, skip_faces=((0, -1, 0),))
    lo, hi = mesh.bounds()
    assert lo.tolist() == [1, 0, 2] and hi.tolist() == [2, 0.5, 4]
    assert mesh.num_triangles == 10
    with pytest.raises(ValueError, match="non-positive"):
        box((0, 0, 0), (0, 1, 1), LOOK)


def test_concatenate_reindexes_faces() -> None:
    """Faces of the second mesh point at its own vertices after concatenation."""
    a = box((0, 0, 0), (1, 1, 1), LOOK, 1)
    b = box((5, 0, 0), (6, 1, 1), LOOK, 2)
    both = SceneMesh.concatenate([a, b])
    assert both.num_triangles == a.num_triangles + b.num_triangles
    second = both.faces[a.num_triangles :]
    assert np.all(both.instance_ids[second] == 2)
    assert both.positions[second][..., 0].min() == 5
