"""Policy checkpoints load with ``weights_only=True``: a truncated file and a pickle that would
run code both give a one-line PolicyCheckpointError, and the code is never run."""

from __future__ import annotations

import builtins
import pickle
from pathlib import Path

import numpy as np
import pytest
import torch

from fsenav.policy.architecture import build_policy
from fsenav.policy.checkpoint import PolicyCheckpointError, export_policy, load_policy, plain_values
from fsenav.policy.networks import PolicyNetConfig
from fsenav.policy.policy_io import PolicyIOConfig

IO = PolicyIOConfig(method="fse", local_size_cells=160, pool=4)
NET = PolicyNetConfig.preset("debug")


class _Payload:
    """Stands for a checkpoint that runs code when read: sets ``builtins.fsenav_payload_ran``."""

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (exec, ("import builtins; builtins.fsenav_payload_ran = True",))


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    policy = build_policy(IO.observation_space(), IO.action_space(), NET)
    path = tmp_path_factory.mktemp("ck") / "policy.pt"
    export_policy(policy, IO, NET, path, {"out_dir": Path("/runs/a"), "radii": (1, 2)})
    return path


def test_the_export_holds_only_plain_values_and_tensors(exported: Path) -> None:
    """The config's Path becomes a str and its tuple stays a tuple; weights_only reads it all."""
    doc = torch.load(exported, weights_only=True)
    assert doc["config"] == {"out_dir": "/runs/a", "radii": (1, 2)}
    assert load_policy(exported, ["fse"]).net == NET


def test_plain_values_by_hand() -> None:
    assert plain_values({"a": (np.int64(3), [Path("x"), None]), 2: np.float32(0.5)}) == {
        "a": (3, ["x", None]),
        "2": 0.5,
    }


def test_a_truncated_checkpoint_gives_one_line(exported: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.pt"
    cut.write_bytes(exported.read_bytes()[:1000])
    with pytest.raises(PolicyCheckpointError, match=r"cut\.pt: unreadable") as err:
        load_policy(cut, ["fse"])
    assert "\n" not in str(err.value)


def test_a_checkpoint_that_would_run_code_is_refused_unrun(tmp_path: Path) -> None:
    """Both a torch.save zip and a bare pickle holding a code-running object are refused."""
    zipped = tmp_path / "zipped.pt"
    torch.save({"format": "fsenav-global-policy", "hook": _Payload()}, zipped)
    bare = tmp_path / "bare.pt"
    bare.write_bytes(pickle.dumps({"hook": _Payload()}, protocol=2))
    vars(builtins).pop("fsenav_payload_ran", None)
    for path in (zipped, bare):
        with pytest.raises(PolicyCheckpointError, match=rf"{path.stem}\.pt: unreadable") as err:
            load_policy(path, ["fse"])
        assert "\n" not in str(err.value)
    assert not hasattr(builtins, "fsenav_payload_ran")
    pickle.loads(bare.read_bytes())  # the payload does run when unpickled unchecked
    assert vars(builtins).pop("fsenav_payload_ran")
