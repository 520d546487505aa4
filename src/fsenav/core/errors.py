"""User-facing errors: the CLI prints their message on one line and exits with code 2.

Raise a subclass of :class:`FsenavError` for bad input a user can fix (unknown name, malformed
file, wrong shape); let programming errors stay ordinary exceptions.
"""

from __future__ import annotations


class FsenavError(Exception):
    """Bad input or a missing resource, explained in one line that says what to do."""

    exit_code = 2
