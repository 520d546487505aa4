"""The subcommand table: one registry, and a top-level help that imports no subcommand."""

from __future__ import annotations

import argparse
import subprocess
import sys

from fsenav.cli import _command_of, build_parser
from fsenav.cli.commands import COMMANDS


def _choices(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_every_module_registers_the_subcommand_its_row_names() -> None:
    """The full parser has exactly the table's subcommands, in its order, each with its own
    arguments; with ``only=name`` that one is complete and the others are bare help lines."""
    full = _choices(build_parser())
    assert list(full) == list(COMMANDS)
    assert all(len(p._actions) >= 2 for p in full.values())  # -h and its own arguments
    for name in COMMANDS:
        only = _choices(build_parser(only=name))
        assert list(only) == list(COMMANDS)
        assert len(only[name]._actions) == len(full[name]._actions)
        assert all(len(p._actions) == 0 for n, p in only.items() if n != name)


def test_the_subcommand_is_the_first_word() -> None:
    """Options before it are skipped; an unknown word or none at all lists the stubs only."""
    assert _command_of(["eval", "--method", "fse"]) == "eval"
    assert _command_of(["--help"]) == ""
    assert _command_of(["nosuch"]) == ""
    assert _command_of(["report", "eval"]) == "report"


def test_top_level_help_imports_no_subcommand() -> None:
    """`fsenav --help` lists every subcommand with its help line and imports neither torch nor
    any subcommand module (it takes a fraction of a second)."""
    code = (
        "import sys\n"
        "from fsenav.cli import main\n"
        "assert main(['--help']) == 0\n"
        "names = ('torch', 'stable_baselines3', 'fsenav.cli.evaluate', 'fsenav.sim.env')\n"
        "heavy = [m for m in names if m in sys.modules]\n"
        "print('HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "HEAVY []" in out.stdout
    for name in COMMANDS:
        assert f"    {name}" in out.stdout
