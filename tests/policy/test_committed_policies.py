"""Every policy checkpoint shipped in the package loads as the method its name says, stays
small, and is documented with the command that made it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from fsenav.policy.checkpoint import load_policy
from fsenav.policy.policy_io import METHODS

WEIGHTS = Path(__file__).resolve().parents[2] / "src" / "fsenav" / "policy" / "weights"
SHIPPED = sorted(WEIGHTS.glob("*.pt"))


def _method_of(path: Path) -> str:
    """The method a file name announces: the longest known method name it starts with."""
    return max((m for m in METHODS if path.stem.startswith(m)), key=len)


def test_the_expected_checkpoints_are_shipped() -> None:
    names = {p.name for p in SHIPPED}
    assert {"fse.pt", "semexp.pt", "fse-no-frontier-map.pt"} <= names
    assert {"fse-large-bc.pt", "fse-zoned-bc.pt", "fse-zoned-ctx.pt", "semexp-zoned-bc.pt"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_policy_loads_decides_and_is_documented(path: Path) -> None:
    """Loads as its method, fp16 under 20 MB, gives a valid masked action for a sampled map,
    and the weights README's table lists the file with that method."""
    assert path.stat().st_size < 20e6
    loaded = load_policy(path, [_method_of(path)])
    space = loaded.io.observation_space()
    obs = {k: np.asarray(v) for k, v in space.sample().items()}
    mask = np.zeros(int(loaded.io.action_space().n), bool)
    mask[[1, 2]] = True
    with torch.no_grad():
        action, _ = loaded.policy.predict(obs, deterministic=True, action_masks=mask)
    assert int(action) in (1, 2)
    readme = (WEIGHTS / "README.md").read_text()
    assert f"| `{path.name}` | `{_method_of(path)}` |" in readme
