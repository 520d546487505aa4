"""Learned goal selectors: a trained global policy behind the GoalSelector interface (III.D).

* :class:`LearnedFrontierSelector` (``fse``, ``fse-no-frontier-map``): one of the 4 frontier
  candidates, chosen by the policy from the agent-centred map crop.
* :class:`LearnedSemExpSelector` (``semexp``): a block of the ``G x G`` goal grid.

Both build the observation and decode the action with :mod:`fsenav.policy.policy_io`, exactly as
the training env does, and take the argmax over the valid actions by default.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from fsenav.policy.base import GlobalStepContext, LongTermGoal, NoGoalAvailableError
from fsenav.policy.checkpoint import load_policy
from fsenav.policy.policy_io import action_mask, build_observation, decode_action


class _LearnedSelector:
    """Shared loading and inference; ``methods`` are the checkpoint methods accepted."""

    methods: Sequence[str] = ()

    def __init__(
        self,
        checkpoint: Path | str,
        deterministic: bool = True,
        device: str = "cpu",
        methods: Sequence[str] | None = None,
    ) -> None:
        self.loaded = load_policy(checkpoint, methods or self.methods, device)
        self.deterministic = deterministic
        self.last_action: int | None = None

    @property
    def method(self) -> str:
        return self.loaded.io.method

    def reset(self) -> None:
        self.last_action = None

    def action(self, context: GlobalStepContext) -> int:
        """The policy's action for ``context`` (masked; argmax unless not deterministic)."""
        io = self.loaded.io
        obs = build_observation(context, io)
        mask = action_mask(context, io)
        with torch.no_grad():
            action, _ = self.loaded.policy.predict(
                obs, deterministic=self.deterministic, action_masks=mask
            )
        return int(np.asarray(action).reshape(-1)[0])

    def select(self, context: GlobalStepContext) -> LongTermGoal:
        self.last_action = self.action(context)
        goal = decode_action(self.last_action, context, self.loaded.io)
        if goal is None:
            raise NoGoalAvailableError("no frontier and nothing explored and free")
        return goal


class LearnedFrontierSelector(_LearnedSelector):
    """FSE's frontier semantic policy: one of the top-4 cost-utility frontiers.

    Args:
        checkpoint: an exported ``fse`` or ``fse-no-frontier-map`` policy (``policy.pt``).
        deterministic: argmax over the valid actions (else sample).
        device: torch device.
        methods: accept only these checkpoint methods (default: both frontier methods).

    Raises:
        PolicyCheckpointError: missing file, other method or shape (one line).
    """

    methods = ("fse", "fse-no-frontier-map")


class LearnedSemExpSelector(_LearnedSelector):
    """SemExp's global policy: a goal anywhere on the local map (a ``G x G`` grid)."""

    methods = ("semexp",)
