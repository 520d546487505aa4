"""Argument types and small helpers shared by the subcommand modules."""

from __future__ import annotations

import argparse
from typing import Final, TypeAlias

SubParsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"

WORLD_NAMES: Final[tuple[str, ...]] = ("default", "large", "zoned")
"""The keys of :data:`fsenav.sim.houses.WORLDS`, spelled here so that building the parsers does
not import the house generator (half a second); a test keeps the two equal."""


def add_world_argument(parser: argparse.ArgumentParser, about: str = "house generator") -> None:
    """``--world NAME`` (default ``default``); the command checks the name with
    :func:`fsenav.sim.houses.world_config`, whose error lists the known ones."""
    parser.add_argument("--world", default="default", help=f"{about}: {', '.join(WORLD_NAMES)}")


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1, got {value}")
    return value


def resolution(text: str) -> tuple[int, int]:
    """argparse type: ``WIDTHxHEIGHT`` in pixels, e.g. ``640x480``."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT such as 640x480, got {text!r}"
        ) from None
    if w < 8 or h < 8:
        raise argparse.ArgumentTypeError(f"resolution {text!r} is too small (at least 8x8)")
    return w, h
