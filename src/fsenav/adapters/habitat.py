"""Run an fsenav agent inside habitat-lab (or any host that uses Habitat's dataset ids).

fsenav agents read Habitat's ObjectNav observations already; what differs between datasets
is the meaning of ``objectgoal``: each dataset numbers its goal categories in its own
``category_to_task_category_id`` (HM3D: chair 0, bed 1, plant 2, toilet 3, tv_monitor 4,
sofa 5), while fsenav's agents expect fsenav's task ids (:data:`GOAL_CATEGORIES` order).
:class:`HabitatAgentAdapter` remaps the id, checks that every dataset category has an
fsenav counterpart, and answers in habitat-lab's action format.

Usage with habitat-lab (its ``Benchmark`` calls ``reset()`` and ``act(observations)``)::

    from fsenav.adapters.habitat import HabitatAgentAdapter
    from fsenav.eval.methods import make_agent
    adapter = HabitatAgentAdapter(make_agent("fse-no-policy", "learned"),
                                  dataset.category_to_task_category_id)

The adapter subclasses ``habitat.Agent`` when habitat-lab is installed; habitat itself is
never required to import fsenav.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from fsenav.core.categories import (
    GOAL_CATEGORIES,
    UnknownCategoryError,
    canonical_category,
    task_id,
)


class _Agent(Protocol):
    def reset(self) -> None: ...

    def act(self, observations: Mapping[str, np.ndarray]) -> int: ...


try:  # pragma: no cover - depends on whether habitat-lab is installed
    from habitat import Agent as _HabitatAgent
except ImportError:  # pragma: no cover
    _HabitatAgent = object


def goal_id_table(category_to_task_category_id: Mapping[str, int]) -> dict[int, int]:
    """Dataset task id -> fsenav task id, from a dataset's ``category_to_task_category_id``.

    Raises:
        UnknownCategoryError: a dataset category that is not one of fsenav's goal categories.
    """
    table: dict[int, int] = {}
    for name, dataset_id in category_to_task_category_id.items():
        canonical = canonical_category(name)
        if canonical not in GOAL_CATEGORIES:
            goals = ", ".join(GOAL_CATEGORIES)
            raise UnknownCategoryError(
                f"dataset goal category {name!r} is not an fsenav goal ({goals})"
            )
        table[int(dataset_id)] = task_id(canonical)
    return table


class HabitatAgentAdapter(_HabitatAgent):
    """habitat.Agent around an fsenav agent, with the dataset's goal ids remapped.

    Args:
        agent: an fsenav agent (``reset()``, ``act(observations) -> int``).
        category_to_task_category_id: the episode dataset's goal category numbering.
        action_dict: answer ``{"action": id}`` (habitat-lab's format) rather than a bare id.
    """

    def __init__(
        self,
        agent: _Agent,
        category_to_task_category_id: Mapping[str, int],
        action_dict: bool = True,
    ) -> None:
        self.agent = agent
        self.goal_ids = goal_id_table(category_to_task_category_id)
        self.action_dict = action_dict

    def reset(self) -> None:
        self.agent.reset()

    def act(self, observations: Mapping[str, Any]) -> dict[str, int] | int:
        """Remap ``objectgoal`` to fsenav's ids and return the wrapped agent's action."""
        dataset_goal = int(np.asarray(observations["objectgoal"]).reshape(-1)[0])
        if dataset_goal not in self.goal_ids:
            raise UnknownCategoryError(
                f"objectgoal {dataset_goal} is not in the dataset's category table {self.goal_ids}"
            )
        obs = dict(observations)
        obs["objectgoal"] = np.array([self.goal_ids[dataset_goal]], np.int64)
        action = int(self.agent.act(obs))
        return {"action": action} if self.action_dict else action
