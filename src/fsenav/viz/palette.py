"""One colour per category and room type, shared by every picture fsenav draws."""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from fsenav.core.categories import CATEGORIES

CATEGORY_COLORS: Final[dict[str, tuple[int, int, int]]] = {
    "chair": (230, 25, 75),
    "couch": (60, 180, 75),
    "potted_plant": (0, 130, 60),
    "bed": (67, 99, 216),
    "toilet": (145, 30, 180),
    "tv": (245, 130, 49),
    "dining_table": (170, 110, 40),
    "sink": (70, 240, 240),
    "refrigerator": (0, 128, 128),
    "oven": (128, 0, 0),
    "bathtub": (220, 190, 255),
    "bookshelf": (154, 99, 36),
    "desk": (255, 225, 25),
    "cabinet": (128, 128, 0),
    "nightstand": (255, 215, 180),
    "wardrobe": (0, 0, 117),
}
"""sRGB 0-255 colour of each category (distinct enough to tell apart in a legend)."""

ROOM_COLORS: Final[dict[str, tuple[int, int, int]]] = {
    "living_room": (250, 240, 215),
    "kitchen": (225, 245, 225),
    "dining_room": (245, 230, 240),
    "bedroom": (225, 232, 250),
    "bathroom": (215, 245, 250),
    "office": (250, 250, 215),
    "hallway": (235, 235, 235),
    "storage": (225, 220, 215),
}
"""Pale floor colours of room types; unknown types are drawn light grey."""

DEFAULT_ROOM_COLOR: Final[tuple[int, int, int]] = (238, 238, 238)


def category_lut() -> NDArray[np.uint8]:
    """(NUM_CATEGORIES + 1, 3) uint8 table: row = 1-based category id, row 0 = black."""
    lut = np.zeros((len(CATEGORIES) + 1, 3), np.uint8)
    for idx, name in enumerate(CATEGORIES, start=1):
        lut[idx] = CATEGORY_COLORS[name]
    return lut


def colorize_semantic(category_ids: NDArray[np.integer]) -> NDArray[np.uint8]:
    """(H, W) 1-based category ids -> (H, W, 3) uint8 colours (background black)."""
    return category_lut()[np.clip(category_ids, 0, len(CATEGORIES))]
