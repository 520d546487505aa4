"""The fixed category list of fsenav's world and the ids that name them.

Three id spaces exist and are kept apart on purpose:

* ``category_id``: 1-based index into :data:`CATEGORIES`, the value of a pixel in the
  ``semantic`` observation; :data:`BACKGROUND_ID` (0) marks walls, floors, ceilings, doors.
* ``task_id``: 0-based index into :data:`GOAL_CATEGORIES`, the value of the ``objectgoal``
  observation, as Habitat's ``category_to_task_category_id`` defines it in episode files.
* map channel: :data:`fsenav` maps keep obstacle and explored first, then one channel per
  category in :data:`CATEGORIES` order (see :func:`map_channel`).
"""

from __future__ import annotations

from typing import Final

from fsenav.core.errors import FsenavError

GOAL_CATEGORIES: Final[tuple[str, ...]] = (
    "chair",
    "couch",
    "potted_plant",
    "bed",
    "toilet",
    "tv",
)
"""The six ObjectNav goal categories, in task-id order (as SemExp's Gibson split orders them)."""

OTHER_CATEGORIES: Final[tuple[str, ...]] = (
    "dining_table",
    "sink",
    "refrigerator",
    "oven",
    "bathtub",
    "bookshelf",
    "desk",
    "cabinet",
    "nightstand",
    "wardrobe",
)
"""Furniture that is not a goal but tells room types apart (context for the policy)."""

CATEGORIES: Final[tuple[str, ...]] = GOAL_CATEGORIES + OTHER_CATEGORIES
"""Every category of the embedded world; goal categories first."""

BACKGROUND_ID: Final[int] = 0
"""Semantic-frame value of pixels that belong to no category (structure, empty space)."""

NUM_CATEGORIES: Final[int] = len(CATEGORIES)

HABITAT_ALIASES: Final[dict[str, str]] = {
    "sofa": "couch",
    "plant": "potted_plant",
    "potted plant": "potted_plant",
    "tv_monitor": "tv",
    "tv monitor": "tv",
    "monitor": "tv",
    "table": "dining_table",
}
"""Names that Gibson/HM3D episode files use for fsenav categories."""


class UnknownCategoryError(FsenavError, ValueError):
    """A category name that is neither an fsenav category nor a known Habitat alias."""


def canonical_category(name: str) -> str:
    """Return fsenav's name for ``name``; Habitat/HM3D aliases (``sofa``, ``tv_monitor``) work."""
    key = name.strip().lower()
    key = HABITAT_ALIASES.get(key, key).replace(" ", "_")
    if key not in CATEGORIES:
        raise UnknownCategoryError(f"unknown category {name!r}; known: {', '.join(CATEGORIES)}")
    return key


def category_id(name: str) -> int:
    """1-based semantic id of a category (0 is background)."""
    return CATEGORIES.index(canonical_category(name)) + 1


def category_name(cat_id: int) -> str:
    """Inverse of :func:`category_id`."""
    if not 1 <= cat_id <= NUM_CATEGORIES:
        raise UnknownCategoryError(f"category id {cat_id} is outside 1..{NUM_CATEGORIES}")
    return CATEGORIES[cat_id - 1]


def task_id(name: str) -> int:
    """0-based ``objectgoal`` id of a goal category."""
    key = canonical_category(name)
    if key not in GOAL_CATEGORIES:
        raise UnknownCategoryError(
            f"{name!r} is not a goal category; goals: {', '.join(GOAL_CATEGORIES)}"
        )
    return GOAL_CATEGORIES.index(key)


def goal_category_name(goal_task_id: int) -> str:
    """Inverse of :func:`task_id`."""
    if not 0 <= goal_task_id < len(GOAL_CATEGORIES):
        raise UnknownCategoryError(
            f"objectgoal {goal_task_id} is outside 0..{len(GOAL_CATEGORIES) - 1}"
        )
    return GOAL_CATEGORIES[goal_task_id]


OBSTACLE_CHANNEL: Final[int] = 0
EXPLORED_CHANNEL: Final[int] = 1
FIRST_CATEGORY_CHANNEL: Final[int] = 2


def map_channel(cat_id: int) -> int:
    """Semantic-map channel that holds category ``cat_id`` (1-based)."""
    return FIRST_CATEGORY_CHANNEL + cat_id - 1
