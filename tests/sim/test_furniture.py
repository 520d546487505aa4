"""Claims about the furniture catalogue and the batch mesh builders it uses."""

from __future__ import annotations

import numpy as np
import pytest

from fsenav.core.categories import CATEGORIES
from fsenav.sim.furniture import FURNITURE_BUILDERS, build_furniture, rotate_xz
from fsenav.sim.primitives import Appearance, box, boxes_mesh, cylinder, cylinders_mesh

# (min height, max height, min footprint side, max footprint side), metres.
SIZES = {
    "chair": (0.8, 1.05, 0.4, 0.55),
    "couch": (0.75, 1.0, 0.75, 2.35),
    "potted_plant": (0.45, 2.0, 0.2, 1.0),
    "bed": (0.85, 1.3, 0.85, 2.25),
    "toilet": (0.7, 0.85, 0.34, 0.7),
    "dining_table": (0.7, 0.8, 0.7, 2.05),
    "sink": (0.9, 1.25, 0.4, 1.05),
    "refrigerator": (1.65, 2.05, 0.55, 0.9),
    "oven": (0.85, 0.95, 0.55, 0.8),
    "bathtub": (0.6, 0.85, 0.65, 1.85),
    "bookshelf": (1.35, 2.15, 0.25, 1.25),
    "desk": (0.72, 0.8, 0.5, 1.65),
    "cabinet": (0.5, 1.95, 0.3, 1.85),
    "nightstand": (0.5, 1.1, 0.3, 0.6),
    "wardrobe": (1.85, 2.25, 0.5, 2.05),
}


def test_catalogue_covers_every_category() -> None:
    """There is exactly one builder per category of CATEGORIES (16)."""
    assert set(FURNITURE_BUILDERS) == set(CATEGORIES) and len(CATEGORIES) == 16


@pytest.mark.parametrize("category", CATEGORIES)
def test_geometry_inside_declared_bbox_with_one_id(category: str) -> None:
    """Over several draws, each model is centred in x/z, stands on y >= 0, its mesh lies exactly
    inside its bbox with a single instance id, and every part has positive extent."""
    rng = np.random.default_rng(0)
    for _ in range(6):
        model = build_furniture(category, rng)
        lo, hi = model.bbox
        assert abs(lo[0] + hi[0]) < 1e-9 and abs(lo[2] + hi[2]) < 1e-9
        assert lo[1] >= 0.0
        assert np.all(model.hi > model.lo)
        mesh = model.mesh(7)
        assert set(np.unique(mesh.instance_ids).tolist()) == {7}
        mlo, mhi = mesh.bounds()
        np.testing.assert_allclose(mlo, lo, atol=1e-5)
        np.testing.assert_allclose(mhi, hi, atol=1e-5)
        assert np.all(mesh.colors >= 0) and np.all(mesh.colors <= 1)


@pytest.mark.parametrize("category", sorted(SIZES))
def test_realistic_sizes(category: str) -> None:
    """Heights and footprint sides stay within realistic ranges for the category."""
    h_lo, h_hi, s_lo, s_hi = SIZES[category]
    rng = np.random.default_rng(1)
    for _ in range(10):
        w, h, d = build_furniture(category, rng).size_xyz
        assert h_lo <= h <= h_hi, (category, h)
        assert s_lo <= min(w, d) and max(w, d) <= s_hi, (category, w, d)


def test_size_varies_per_instance() -> None:
    """Two draws of one category differ in size (per-instance variation)."""
    rng = np.random.default_rng(2)
    for cat in CATEGORIES:
        assert build_furniture(cat, rng).size_xyz != build_furniture(cat, rng).size_xyz


def test_tv_panels_and_screen() -> None:
    """A wall tv spans 0.5-1.5 m from the floor; a stand tv on a 0.5-0.6 m console does too; the
    front-most part (the screen) is dark and faces +z."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        wall = build_furniture("tv", rng, "wall")
        assert wall.bbox[0][1] >= 0.5 and wall.bbox[1][1] <= 1.5
        stand = build_furniture("tv", rng, "stand")
        assert stand.bbox[0][1] == 0.0 and stand.bbox[1][1] + 0.6 <= 1.5 + 1e-9
        for m in (wall, stand):
            tall = (m.hi[:, 1] - m.lo[:, 1]) > 0.3  # panel-sized parts, not the foot
            screen = int(np.argmax(np.where(tall, m.hi[:, 2], -np.inf)))
            assert m.colors[screen].max() <= 0.1
            w, _, d = m.size_xyz
            assert d < 0.3 and w > 2 * d


def test_composites_have_their_parts() -> None:
    """Composite objects have at least the parts that make them recognisable."""
    rng = np.random.default_rng(4)
    minimum = {"couch": 9, "chair": 5, "bed": 6, "toilet": 5, "dining_table": 2, "bookshelf": 8}
    for cat, n in minimum.items():
        assert build_furniture(cat, rng).num_parts >= n, cat
    toilet = build_furniture("toilet", rng)
    assert toilet.is_cylinder.sum() >= 2  # pedestal and bowl


def test_quarter_turns() -> None:
    """Turn 1 sends the front +z to +x; a turned model's mesh matches its turned bbox; four turns
    give back the original."""
    assert rotate_xz((0.0, 1.0), 1) == (1.0, 0.0)
    assert rotate_xz((0.0, 1.0), 2) == (0.0, -1.0)
    model = build_furniture("bed", np.random.default_rng(5))
    (x0, y0, z0), (x1, y1, z1) = model.bbox
    turned = model.transformed(1, (2.0, 0.0, 3.0))
    assert turned.front_xz == (1.0, 0.0)
    np.testing.assert_allclose(turned.bbox[0], (z0 + 2.0, y0, -x1 + 3.0))
    np.testing.assert_allclose(turned.bbox[1], (z1 + 2.0, y1, -x0 + 3.0))
    mlo, mhi = turned.mesh(1).bounds()
    np.testing.assert_allclose(mlo, turned.bbox[0], atol=1e-5)
    np.testing.assert_allclose(mhi, turned.bbox[1], atol=1e-5)
    back = model.transformed(4, (0.0, 0.0, 0.0))
    assert np.array_equal(back.lo, model.lo) and np.array_equal(back.hi, model.hi)


def test_colour_is_not_a_category_lookup() -> None:
    """Mean object colour alone classifies categories poorly (nearest centroid < 50 % right):
    colour distributions overlap across categories on purpose."""
    rng = np.random.default_rng(6)
    feats, labels = [], []
    for k, cat in enumerate(CATEGORIES):
        for _ in range(25):
            m = build_furniture(cat, rng)
            vol = np.prod(m.hi - m.lo, axis=1)
            feats.append((m.colors * vol[:, None]).sum(axis=0) / vol.sum())
            labels.append(k)
    x, y = np.asarray(feats), np.asarray(labels)
    centroids = np.stack([x[y == k].mean(axis=0) for k in range(len(CATEGORIES))])
    pred = np.argmin(((x[:, None, :] - centroids[None]) ** 2).sum(-1), axis=1)
    assert (pred == y).mean() < 0.5


def test_boxes_mesh_matches_box() -> None:
    """The batch box builder gives the same triangles (positions, normals, winding) as box()."""
    look = Appearance((0.2, 0.4, 0.6), (0.1, 0.1, 0.1))
    one = box((0.0, 0.0, 0.0), (1.0, 2.0, 3.0), look, 4)
    batch = boxes_mesh(
        np.array([[0.0, 0.0, 0.0]]),
        np.array([[1.0, 2.0, 3.0]]),
        np.array([look.color]),
        np.array([look.color2]),
        np.array([[0.0, 0.5]]),
        np.array([4]),
    )
    assert np.array_equal(one.positions[one.faces], batch.positions[batch.faces])
    assert np.array_equal(one.normals, batch.normals) and np.array_equal(one.colors, batch.colors)


def test_cylinders_mesh_winding_and_extent() -> None:
    """Batch cylinders: every triangle winds counter-clockwise about its stored normal, and the
    bounds are the exact square of the radius (segments a multiple of 4), like cylinder()."""
    mesh = cylinders_mesh(
        np.array([[1.0, 2.0], [-1.0, 0.0]]),
        np.array([0.5, 0.2]),
        np.array([[0.0, 1.0], [0.3, 0.4]]),
        np.ones((2, 3)) * 0.5,
        np.ones((2, 3)) * 0.5,
        np.zeros((2, 2)),
        np.array([1, 2]),
        segments=16,
    )
    p = mesh.positions[mesh.faces]
    geo = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.einsum("ij,ij->i", geo, mesh.normals[mesh.faces[:, 0]]) > 0)
    first = mesh.positions[mesh.instance_ids == 1]
    np.testing.assert_allclose(first.min(axis=0), (0.5, 0.0, 1.5), atol=1e-6)
    np.testing.assert_allclose(first.max(axis=0), (1.5, 1.0, 2.5), atol=1e-6)
    ref = cylinder((1.0, 2.0), 0.5, 0.0, 1.0, Appearance((0.5, 0.5, 0.5)), 1, segments=16)
    assert ref.num_triangles == mesh.num_triangles // 2
