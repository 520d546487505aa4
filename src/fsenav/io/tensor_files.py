"""Reading ``torch.save`` files safely: tensors and plain values only, never code.

Every checkpoint fsenav reads (policy exports, segmenter weights, a segmenter training run's
state) goes through :func:`load_tensors`, which unpickles with ``weights_only=True``: a
tampered file holding an object whose unpickling would run code is refused before it runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch


class UnreadableTensorFileError(Exception):
    """A ``torch.save`` file that is truncated, corrupt, or holds more than tensors and plain
    values; the message is one line (callers add the file and what they expected)."""


def load_tensors(path: Path | str, map_location: str | torch.device = "cpu") -> Any:
    """``torch.load(path, weights_only=True)`` onto ``map_location``.

    Raises:
        UnreadableTensorFileError: the file cannot be read that way (message: one line).
    """
    try:
        return torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # torch raises many types for a truncated or tampered file
        raise UnreadableTensorFileError(
            f"unreadable or holds more than tensors and plain values ({type(exc).__name__})"
        ) from None
