"""The Habitat adapter remaps dataset goal ids onto fsenav's and keeps habitat.Agent's API."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pytest

from fsenav.adapters.habitat import HabitatAgentAdapter, goal_id_table
from fsenav.core.categories import UnknownCategoryError, task_id

HM3D = {"chair": 0, "bed": 1, "plant": 2, "toilet": 3, "tv_monitor": 4, "sofa": 5}


class _Recorder:
    def __init__(self) -> None:
        self.goals: list[int] = []
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def act(self, observations: Mapping[str, np.ndarray]) -> int:
        self.goals.append(int(observations["objectgoal"][0]))
        return 1


def test_hm3d_ids_map_onto_fsenav_task_ids() -> None:
    """HM3D's sofa (5) is fsenav's couch, its bed (1) fsenav's bed, and so on for all six."""
    table = goal_id_table(HM3D)
    assert table[5] == task_id("couch")
    assert table[1] == task_id("bed")
    assert table[4] == task_id("tv")
    assert sorted(table.values()) == list(range(6))


def test_adapter_passes_remapped_goal_and_answers_in_habitat_format() -> None:
    """The wrapped agent sees fsenav's id; the answer is habitat-lab's {'action': id}."""
    inner = _Recorder()
    adapter = HabitatAgentAdapter(inner, HM3D)
    adapter.reset()
    obs = {"objectgoal": np.array([5]), "rgb": np.zeros((2, 2, 3), np.uint8)}
    assert adapter.act(obs) == {"action": 1}
    assert inner.goals == [task_id("couch")] and inner.resets == 1
    assert obs["objectgoal"][0] == 5  # the caller's observation is not changed


def test_unknown_dataset_category_or_goal_id_is_refused() -> None:
    """A dataset goal fsenav does not know, or an id outside the table, raises a clear error."""
    with pytest.raises(UnknownCategoryError, match="fireplace"):
        goal_id_table({"fireplace": 0})
    adapter = HabitatAgentAdapter(_Recorder(), HM3D)
    with pytest.raises(UnknownCategoryError, match="objectgoal 9"):
        adapter.act({"objectgoal": np.array([9])})
