"""Argument types and small helpers shared by the subcommand modules.

Defaults come from the library's configs: :func:`add_field` gives a flag the default of a
dataclass field and, unless told otherwise, the field's attribute docstring as its help, and
:class:`HelpFormatter` prints every default in ``--help``, so the two cannot drift apart.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import inspect
import re
import textwrap
from collections.abc import Callable
from typing import Any, Final, NoReturn, TypeAlias

from fsenav.core.observations import CameraConfig

WORLD_NAMES: Final[tuple[str, ...]] = ("homes", "simple", "large", "zoned", "default")
"""The keys of :data:`fsenav.sim.houses.WORLDS`, spelled here so that building the parsers does
not import the house generator (half a second); a test keeps the two equal."""

DEFAULT_WORLD: Final[str] = "homes"
""":data:`fsenav.sim.houses.DEFAULT_WORLD`, spelled here for the reason of :data:`WORLD_NAMES`
(a test keeps the two equal)."""

LEGACY_WORLD: Final[str] = "default"
""":data:`fsenav.sim.houses.UNNAMED_WORLD`: the old name of ``simple``, still accepted (the
manifests and runs written before carry it), listed last in help."""


def world_names_text() -> str:
    """The world names as ``--help`` lists them: the default first, the old name marked."""
    names = [n for n in WORLD_NAMES if n != LEGACY_WORLD]
    return f"{', '.join(names)}, or {LEGACY_WORLD} (the old name of simple)"


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends ``(default: X)`` to each option's help, except where there is nothing to show
    (no default, an off switch) or the help already says it."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        nothing = action.default is None or action.default is False or action.default == []
        if nothing or "%(default)" in text or "default:" in text:
            return text
        return super()._get_help_string(action)


class RawDescriptionHelpFormatter(argparse.RawDescriptionHelpFormatter, HelpFormatter):
    """:class:`HelpFormatter` that keeps the description's line breaks (examples)."""


class Parser(argparse.ArgumentParser):
    """The parser of ``fsenav`` and of every subcommand (argparse makes subparsers of the
    parent's class): defaults shown in ``--help``, whole option names only (an old name that
    is a prefix of a new one must not pass for it), and a usage error in one line."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


SubParsers: TypeAlias = "argparse._SubParsersAction[Parser]"


def config_default(config: type, name: str) -> Any:
    """The default of the dataclass field ``name`` of ``config`` (its factory called)."""
    for f in dataclasses.fields(config):
        if f.name == name:
            if f.default is not dataclasses.MISSING:
                return f.default
            if f.default_factory is not dataclasses.MISSING:
                return f.default_factory()
            raise TypeError(f"{config.__name__}.{name} has no default")
    raise AttributeError(f"{config.__name__} has no field {name!r}")


def param_default(function: Callable[..., Any], name: str) -> Any:
    """The default of parameter ``name`` of ``function``."""
    default = inspect.signature(function).parameters[name].default
    if default is inspect.Parameter.empty:
        raise TypeError(f"{function.__qualname__}({name}) has no default")
    return default


def config_doc(config: type, name: str) -> str:
    """The attribute docstring of field ``name`` (the string after it in the class body), as
    plain one-paragraph ``--help`` text."""
    try:
        return _field_docs(config)[name]
    except KeyError:
        raise AttributeError(f"{config.__name__}.{name} has no docstring") from None


_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")


def _plain(doc: str) -> str:
    """reST -> argparse help: roles and literals unquoted, ``%`` escaped, one line."""
    text = _ROLE.sub(lambda m: m.group(1), doc).replace("``", "")
    return " ".join(text.split()).replace("%", "%%")


@functools.cache
def _field_docs(config: type) -> dict[str, str]:
    body = ast.parse(textwrap.dedent(inspect.getsource(config))).body[0]
    assert isinstance(body, ast.ClassDef)
    docs = {}
    for node, after in zip(body.body, body.body[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            docs[node.target.id] = _plain(after.value.value)
    return docs


def add_field(
    parser: argparse.ArgumentParser,
    flag: str,
    config: type,
    name: str,
    help: str | None = None,
    **kwargs: Any,
) -> argparse.Action:
    """``parser.add_argument(flag, ...)`` whose default is ``config``'s field ``name`` and whose
    help is that field's docstring unless ``help`` is given."""
    text = help if help is not None else config_doc(config, name)
    return parser.add_argument(flag, default=config_default(config, name), help=text, **kwargs)


def add_world_argument(
    parser: argparse.ArgumentParser, about: str = "house generator", default: str = DEFAULT_WORLD
) -> None:
    """``--world NAME`` (default: :data:`DEFAULT_WORLD`, or a config's); the command checks the
    name with :func:`fsenav.sim.houses.world_config`, whose error lists the known ones."""
    parser.add_argument("--world", default=default, help=f"{about}: {world_names_text()}")


DEFAULT_FLOORS: Final[int] = 1
""":attr:`fsenav.sim.houses.HouseConfig.floors`'s default, spelled here for the reason of
:data:`WORLD_NAMES` (a test keeps the two equal)."""


def add_floors_argument(parser: argparse.ArgumentParser) -> None:
    """``--floors N``: storeys of each house; the command checks it with
    :func:`fsenav.sim.houses.world_config`."""
    parser.add_argument(
        "--floors",
        type=int,
        default=DEFAULT_FLOORS,
        help="storeys of each house, 1-3 (more than one: --world homes only), joined by stairs",
    )


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _int_at_least(text, 0)


def _int_at_least(text: str, low: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"expected a number >= {low}, got {value}")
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


def size_text(width_px: int, height_px: int) -> str:
    """``WIDTHxHEIGHT``: a size default as :func:`resolution` reads it (argparse converts a
    string default with the argument's type), so ``--help`` shows ``640x480``."""
    return f"{width_px}x{height_px}"


def camera_size_text(camera: CameraConfig) -> str:
    """A camera's frame size as a ``--size`` default."""
    return size_text(camera.width_px, camera.height_px)
