"""Shipping a trained global policy: fp16 export and checked loading.

An exported checkpoint is one ``torch.save`` file holding ``format``, ``version``, ``method``,
``io`` (:class:`~fsenav.policy.policy_io.PolicyIOConfig` fields), ``net``
(:class:`~fsenav.policy.networks.PolicyNetConfig` fields), ``config`` (the resolved training
config, for the record) and ``state_dict`` (the SB3 policy's tensors, floating ones in fp16).
Everything but the tensors is written as plain values (str, int, float, bool, None, lists, tuples
and dicts: paths become strings), so the file loads with ``torch.load(weights_only=True)``: a
tampered file cannot run code when read. Every failure to load names the file and what was
expected, on one line.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import torch

from fsenav.core.errors import FsenavError
from fsenav.io.tensor_files import UnreadableTensorFileError, load_tensors
from fsenav.policy.architecture import build_policy
from fsenav.policy.networks import PolicyNetConfig
from fsenav.policy.policy_io import PolicyIOConfig

FORMAT = "fsenav-global-policy"
VERSION = 1
DEFAULT_MAX_MB = 20.0
"""Largest export accepted for committing."""


class PolicyCheckpointError(FsenavError):
    """A missing, foreign, truncated, tampered, wrong-method or wrong-shape policy checkpoint."""


def plain_values(value: Any) -> Any:
    """``value`` with every leaf a str, int, float, bool or None (what weights_only loads).

    Mappings become dicts with str keys, lists stay lists and tuples (named ones too) tuples;
    enums become their value, numpy scalars Python numbers, paths and anything else their str.
    """
    if value is None or type(value) in (str, bool, int, float):
        return value
    if isinstance(value, Enum):
        return plain_values(value.value)
    if isinstance(value, np.generic):
        return plain_values(value.item())
    if isinstance(value, Mapping):
        return {str(k): plain_values(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return tuple(plain_values(v) for v in value)
    if isinstance(value, list):
        return [plain_values(v) for v in value]
    return str(value)


@dataclass(frozen=True, eq=False)
class LoadedPolicy:
    """A policy ready for inference.

    Attributes:
        policy: the SB3 ``MaskableMultiInputActorCriticPolicy`` in eval mode (float32).
        io: its observation/action layout.
        net: its layer sizes.
        path: where it came from.
    """

    policy: Any
    io: PolicyIOConfig
    net: PolicyNetConfig
    path: Path


def export_policy(
    policy: Any,
    io_config: PolicyIOConfig,
    net: PolicyNetConfig,
    path: Path | str,
    config: Mapping[str, Any] | None = None,
    max_mb: float | None = DEFAULT_MAX_MB,
) -> int:
    """Write the fp16 checkpoint of an SB3 policy; returns its size in bytes.

    Raises:
        PolicyCheckpointError: the file would exceed ``max_mb`` (nothing is written).
    """
    state = {
        k: (v.detach().cpu().half() if v.is_floating_point() else v.detach().cpu())
        for k, v in policy.state_dict().items()
    }
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "method": io_config.method,
        "io": plain_values(asdict(io_config)),
        "net": plain_values(asdict(net)),
        "config": plain_values(dict(config or {})),
        "state_dict": state,
    }
    buffer = io.BytesIO()
    torch.save(doc, buffer)
    size = buffer.getbuffer().nbytes
    if max_mb is not None and size > max_mb * 1e6:
        raise PolicyCheckpointError(
            f"{path}: the fp16 {net.name} policy takes {size / 1e6:.1f} MB, over the "
            f"{max_mb:g} MB limit; export a smaller preset (e.g. --preset cpu)"
        )
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(target.suffix + ".tmp")
    tmp.write_bytes(buffer.getvalue())
    tmp.replace(target)
    return size


def _read(path: Path, expected: str) -> dict[str, Any]:
    if not path.is_file():
        raise PolicyCheckpointError(
            f"{path}: no such policy checkpoint (expected a {expected} checkpoint; "
            f"train one with `fsenav train --method {expected.split('|')[0]} --out DIR`)"
        )
    try:
        doc = load_tensors(path)
    except UnreadableTensorFileError as exc:
        raise PolicyCheckpointError(f"{path}: {exc}; expected a {expected} checkpoint") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise PolicyCheckpointError(
            f"{path}: not an fsenav global-policy checkpoint (expected a {expected} one "
            "written by `fsenav train`)"
        )
    return doc


def _net_config(fields: Mapping[str, Any]) -> PolicyNetConfig:
    values: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}
    return PolicyNetConfig(**values)


def load_policy(path: Path | str, methods: Sequence[str], device: str = "cpu") -> LoadedPolicy:
    """Load an exported checkpoint whose method is one of ``methods``.

    Raises:
        PolicyCheckpointError: missing file, foreign format, another method, or weights that do
            not fit the network the checkpoint describes (one line naming the file).
    """
    file = Path(path)
    expected = "|".join(methods)
    doc = _read(file, expected)
    if doc.get("method") not in methods:
        raise PolicyCheckpointError(
            f"{file}: holds a {doc.get('method')!r} policy, expected {expected}"
        )
    try:
        io_config = PolicyIOConfig(**doc["io"])
        net = _net_config(doc["net"])
        policy = build_policy(io_config.observation_space(), io_config.action_space(), net)
        state = {k: v.float() if v.is_floating_point() else v for k, v in doc["state_dict"].items()}
        policy.load_state_dict(state, strict=True)
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        first = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else type(exc).__name__
        raise PolicyCheckpointError(
            f"{file}: weights do not fit a {expected} network as described ({first})"
        ) from None
    return LoadedPolicy(policy.to(torch.device(device)), io_config, net, file)
