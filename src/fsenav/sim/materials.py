"""Colour and pattern distributions of furniture, floors, walls and light.

Appearance is sampled per instance from a small set of *materials* (wood, fabric, ceramic,
metal, ...). Each material is a box in HSV space plus a pattern kind and a pattern-scale range
(metres). Categories draw from shared materials (a bed, a couch and a chair cushion all use
``fabric``; tables, shelves, wardrobes and nightstands all use ``wood``; toilets, sinks and tubs
use ``ceramic``), so colour distributions overlap across categories on purpose: a segmenter
must use shape and context, not a colour lookup.

Colours are linear RGB in [0, 1], the renderer's convention (:class:`~fsenav.sim.scene.SceneMesh`).
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass
from typing import Final

import numpy as np

from fsenav.sim.primitives import Appearance
from fsenav.sim.scene import Lighting, Pattern


@dataclass(frozen=True)
class Material:
    """A distribution over appearances: HSV box, second-colour shift, pattern and its scale.

    Attributes:
        hue: ``(lo, hi)`` hue range in turns [0, 1]; ``lo > hi`` wraps around red.
        sat: ``(lo, hi)`` saturation range.
        val: ``(lo, hi)`` value (brightness) range.
        pattern: procedural pattern of the surface.
        scale_m: ``(lo, hi)`` pattern feature size, metres (tile edge, plank width, noise cell).
        contrast: how much darker/lighter the second colour is, as a value offset range.
    """

    hue: tuple[float, float]
    sat: tuple[float, float]
    val: tuple[float, float]
    pattern: Pattern = Pattern.FLAT
    scale_m: tuple[float, float] = (0.3, 0.6)
    contrast: tuple[float, float] = (0.0, 0.0)


MATERIALS: Final[dict[str, Material]] = {
    # Furniture.
    "wood": Material(
        (0.04, 0.11), (0.35, 0.75), (0.22, 0.78), Pattern.PLANKS, (0.05, 0.15), (0.06, 0.16)
    ),
    "painted": Material((0.0, 1.0), (0.0, 0.35), (0.45, 0.95), Pattern.FLAT),
    "fabric": Material(
        (0.0, 1.0), (0.08, 0.6), (0.18, 0.8), Pattern.NOISE, (0.02, 0.08), (0.04, 0.12)
    ),
    "linen": Material(
        (0.0, 1.0), (0.0, 0.25), (0.7, 0.97), Pattern.NOISE, (0.02, 0.06), (0.02, 0.06)
    ),
    "leather": Material(
        (0.02, 0.09), (0.3, 0.7), (0.1, 0.45), Pattern.NOISE, (0.03, 0.1), (0.02, 0.06)
    ),
    "metal": Material((0.0, 1.0), (0.0, 0.06), (0.35, 0.85), Pattern.FLAT),
    "dark": Material((0.0, 1.0), (0.0, 0.1), (0.03, 0.14), Pattern.FLAT),
    "screen": Material((0.55, 0.7), (0.05, 0.3), (0.02, 0.1), Pattern.FLAT),
    "appliance": Material((0.0, 1.0), (0.0, 0.05), (0.55, 0.97), Pattern.FLAT),
    "ceramic": Material((0.0, 1.0), (0.0, 0.06), (0.82, 0.98), Pattern.FLAT),
    "terracotta": Material((0.02, 0.07), (0.45, 0.8), (0.35, 0.7), Pattern.FLAT),
    "foliage": Material(
        (0.2, 0.38), (0.45, 0.85), (0.15, 0.55), Pattern.NOISE, (0.03, 0.1), (0.06, 0.15)
    ),
    "soil": Material(
        (0.05, 0.09), (0.4, 0.7), (0.08, 0.2), Pattern.NOISE, (0.02, 0.05), (0.02, 0.04)
    ),
    "books": Material((0.0, 1.0), (0.2, 0.8), (0.2, 0.85), Pattern.FLAT),
    "counter": Material(
        (0.0, 1.0), (0.0, 0.2), (0.15, 0.9), Pattern.NOISE, (0.02, 0.06), (0.03, 0.1)
    ),
    "frame": Material((0.0, 1.0), (0.0, 0.08), (0.75, 0.97), Pattern.FLAT),
    # Surfaces.
    "floor_wood": Material(
        (0.05, 0.1), (0.3, 0.7), (0.3, 0.75), Pattern.PLANKS, (0.12, 0.25), (0.05, 0.14)
    ),
    "floor_tile": Material(
        (0.0, 1.0), (0.0, 0.25), (0.45, 0.92), Pattern.TILES, (0.2, 0.6), (0.08, 0.2)
    ),
    "floor_carpet": Material(
        (0.0, 1.0), (0.05, 0.45), (0.25, 0.75), Pattern.NOISE, (0.03, 0.1), (0.03, 0.08)
    ),
    "floor_concrete": Material(
        (0.0, 1.0), (0.0, 0.06), (0.35, 0.6), Pattern.NOISE, (0.2, 0.6), (0.03, 0.08)
    ),
    "wall_plain": Material((0.0, 1.0), (0.0, 0.2), (0.65, 0.95), Pattern.FLAT),
    "wall_plaster": Material(
        (0.0, 1.0), (0.0, 0.25), (0.6, 0.93), Pattern.NOISE, (0.2, 0.6), (0.02, 0.06)
    ),
    "wall_paper": Material(
        (0.0, 1.0), (0.05, 0.4), (0.55, 0.92), Pattern.STRIPES, (0.1, 0.4), (0.05, 0.15)
    ),
    "wall_tile": Material(
        (0.0, 1.0), (0.0, 0.2), (0.7, 0.97), Pattern.TILES, (0.1, 0.3), (0.08, 0.18)
    ),
    "ceiling": Material((0.0, 1.0), (0.0, 0.05), (0.82, 0.97), Pattern.FLAT),
}
"""Every material by name; categories and surfaces refer to these names."""

FLOOR_MATERIALS: Final[dict[str, tuple[tuple[str, float], ...]]] = {
    "living_room": (("floor_wood", 0.6), ("floor_carpet", 0.3), ("floor_tile", 0.1)),
    "kitchen": (("floor_tile", 0.8), ("floor_wood", 0.2)),
    "dining_room": (("floor_wood", 0.7), ("floor_tile", 0.3)),
    "bedroom": (("floor_carpet", 0.5), ("floor_wood", 0.5)),
    "bathroom": (("floor_tile", 1.0),),
    "office": (("floor_carpet", 0.5), ("floor_wood", 0.5)),
    "hallway": (("floor_wood", 0.6), ("floor_tile", 0.4)),
    "storage": (("floor_concrete", 0.7), ("floor_tile", 0.3)),
}
"""Floor material probabilities by room type."""

WALL_MATERIALS: Final[dict[str, tuple[tuple[str, float], ...]]] = {
    "bathroom": (("wall_tile", 0.6), ("wall_plain", 0.4)),
    "kitchen": (("wall_plain", 0.5), ("wall_tile", 0.3), ("wall_plaster", 0.2)),
    "storage": (("wall_plaster", 0.7), ("wall_plain", 0.3)),
}
"""Wall material probabilities by room type; other rooms use :data:`DEFAULT_WALL_MATERIALS`."""

DEFAULT_WALL_MATERIALS: Final[tuple[tuple[str, float], ...]] = (
    ("wall_plain", 0.45),
    ("wall_plaster", 0.3),
    ("wall_paper", 0.25),
)


def hsv_to_rgb(h: float, s: float, v: float) -> tuple[float, float, float]:
    """HSV (each in [0, 1]) to RGB in [0, 1]."""
    r, g, b = colorsys.hsv_to_rgb(h % 1.0, min(max(s, 0.0), 1.0), min(max(v, 0.0), 1.0))
    return (float(r), float(g), float(b))


def _uniform(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    lo, hi = lo_hi
    return float(rng.uniform(lo, hi)) if hi > lo else float(lo)


def _hue(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    lo, hi = lo_hi
    if lo > hi:  # wraps through red
        return float(rng.uniform(lo, hi + 1.0)) % 1.0
    return _uniform(rng, lo_hi)


def sample_look(rng: np.random.Generator, material: str) -> Appearance:
    """One appearance drawn from the named :data:`MATERIALS` entry.

    The second colour has the same hue and saturation and a value shifted by the material's
    ``contrast`` (darker for wood grain and grout, either way for fabric noise).
    """
    mat = MATERIALS[material]
    h, s, v = _hue(rng, mat.hue), _uniform(rng, mat.sat), _uniform(rng, mat.val)
    dv = _uniform(rng, mat.contrast)
    v2 = v - dv if v - dv >= 0.05 else v + dv
    return Appearance(
        color=hsv_to_rgb(h, s, v),
        color2=hsv_to_rgb(h, min(1.0, s * 1.05), v2),
        pattern=mat.pattern,
        pattern_scale_m=round(_uniform(rng, mat.scale_m), 4),
    )


def jitter_look(rng: np.random.Generator, look: Appearance, amount: float = 0.04) -> Appearance:
    """A slight variation of ``look`` (per-part variation inside one object), RGB in [0, 1]."""
    d = float(rng.uniform(-amount, amount))

    def shift(c: tuple[float, float, float]) -> tuple[float, float, float]:
        r, g, b = (min(1.0, max(0.0, x + d)) for x in c)
        return (r, g, b)

    c2 = look.color2 if look.color2 is not None else look.color
    return Appearance(shift(look.color), shift(c2), look.pattern, look.pattern_scale_m)


def choose_material(rng: np.random.Generator, options: tuple[tuple[str, float], ...]) -> str:
    """Draw a material name from ``(name, probability)`` pairs (probabilities are normalised)."""
    names = [n for n, _ in options]
    p = np.asarray([w for _, w in options], np.float64)
    return names[int(rng.choice(len(names), p=p / p.sum()))]


def floor_look(rng: np.random.Generator, room_type: str) -> Appearance:
    """Floor appearance of a room of ``room_type`` (planks, tiles, carpet or concrete)."""
    options = FLOOR_MATERIALS.get(room_type, (("floor_wood", 1.0),))
    return sample_look(rng, choose_material(rng, options))


def wall_look(rng: np.random.Generator, room_type: str) -> Appearance:
    """Inner wall appearance of a room of ``room_type`` (flat, plaster, stripes or tiles)."""
    return sample_look(
        rng, choose_material(rng, WALL_MATERIALS.get(room_type, DEFAULT_WALL_MATERIALS))
    )


def color_temperature_rgb(kelvin: float) -> tuple[float, float, float]:
    """Approximate RGB (max component 1) of a black body at ``kelvin`` (1000-10000 K)."""
    t = kelvin / 100.0
    r = 1.0 if t <= 66 else min(1.0, 1.292936 * (t - 60) ** -0.1332047592)
    g = (
        0.390081579 * math.log(t) - 0.631841444
        if t <= 66
        else 1.129890861 * (t - 60) ** -0.0755148492
    )
    if t >= 66:
        b = 1.0
    elif t <= 19:
        b = 0.0
    else:
        b = 0.543206789 * math.log(t - 10) - 1.19625408
    return (r, min(1.0, max(0.0, g)), min(1.0, max(0.0, b)))


def sample_lighting(rng: np.random.Generator) -> Lighting:
    """A house's light: key direction from 40-75 deg elevation, 2700-6500 K, varied strengths."""
    azimuth = float(rng.uniform(0.0, 2.0 * math.pi))
    elevation = math.radians(float(rng.uniform(40.0, 75.0)))
    direction = (
        round(math.cos(elevation) * math.cos(azimuth), 6),
        round(-math.sin(elevation), 6),
        round(math.cos(elevation) * math.sin(azimuth), 6),
    )
    r, g, b = color_temperature_rgb(float(rng.uniform(2700.0, 6500.0)))
    return Lighting(
        direction=direction,
        color=(round(r, 6), round(g, 6), round(b, 6)),
        intensity=round(float(rng.uniform(0.5, 0.9)), 6),
        ambient=round(float(rng.uniform(0.25, 0.45)), 6),
    )
