"""Two evaluation runs compared episode by episode: which outcome each episode of the first run
became in the second, and what the second costs in steps where both succeed.

A mean over all episodes mixes two effects of a change such as verification before STOP: the
episodes it turns from a failure into a longer success, and what it adds to episodes that
succeed either way. Pairing the same episode ids keeps them apart.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from fsenav.core.errors import FsenavError
from fsenav.eval.outcomes import Outcome, record_outcome


class PairingError(FsenavError):
    """Two runs that share no episode."""


@dataclass(frozen=True)
class PairedRuns:
    """What :func:`pair_runs` found.

    Attributes:
        episodes: episode ids in both runs.
        transitions: outcome in the first run -> outcome in the second -> episodes.
        gained: episodes that succeed in the second run only.
        lost: episodes that succeed in the first run only.
        both_succeed: episodes that succeed in both.
        steps_first: mean steps of the first run over ``both_succeed`` (NaN if none).
        steps_second: the same for the second run.
    """

    episodes: int
    transitions: dict[str, dict[str, int]]
    gained: int
    lost: int
    both_succeed: int
    steps_first: float
    steps_second: float


def pair_runs(
    first: Sequence[Mapping[str, Any]], second: Sequence[Mapping[str, Any]]
) -> PairedRuns:
    """Pair two runs' ``episodes.jsonl`` records by ``episode_id``.

    Raises:
        PairingError: no episode id is in both.
    """
    a = {r["episode_id"]: r for r in first}
    b = {r["episode_id"]: r for r in second}
    common = sorted(set(a) & set(b))
    if not common:
        raise PairingError("the two runs share no episode; pair runs of the same split")
    transitions: dict[str, dict[str, int]] = {}
    gained = lost = 0
    both: list[str] = []
    for eid in common:
        oa, ob = record_outcome(a[eid]), record_outcome(b[eid])
        row = transitions.setdefault(oa.value, {})
        row[ob.value] = row.get(ob.value, 0) + 1
        sa, sb = oa is Outcome.SUCCESS, ob is Outcome.SUCCESS
        gained += int(sb and not sa)
        lost += int(sa and not sb)
        if sa and sb:
            both.append(eid)

    def mean_steps(records: Mapping[str, Mapping[str, Any]]) -> float:
        return sum(float(records[e]["steps"]) for e in both) / len(both) if both else float("nan")

    return PairedRuns(
        episodes=len(common),
        transitions=transitions,
        gained=gained,
        lost=lost,
        both_succeed=len(both),
        steps_first=mean_steps(a),
        steps_second=mean_steps(b),
    )


def paired_table(first_name: str, second_name: str, paired: PairedRuns) -> str:
    """Markdown: the outcome transitions (rows: first run, columns: second) and a line of
    successes gained and lost and the steps where both succeed."""
    present = [o.value for o in Outcome]
    rows = [o for o in present if o in paired.transitions]
    cols = [o for o in present if any(o in r for r in paired.transitions.values())]
    lines = [
        f"Paired by episode ({paired.episodes} in both): rows `{first_name}`, "
        f"columns `{second_name}`\n",
        "| outcome | " + " | ".join(cols) + " |",
        "|" + "---|" * (len(cols) + 1),
    ]
    for o in rows:
        cells = [str(paired.transitions[o].get(c, 0)) for c in cols]
        lines.append(f"| {o} | " + " | ".join(cells) + " |")
    growth = (
        f" ({100.0 * (paired.steps_second / paired.steps_first - 1.0):+.1f}%)"
        if paired.both_succeed and paired.steps_first > 0
        else ""
    )
    lines.append(
        f"\nSuccesses gained {paired.gained}, lost {paired.lost}; on the {paired.both_succeed} "
        f"episodes that succeed in both, mean steps {paired.steps_first:.1f} -> "
        f"{paired.steps_second:.1f}{growth}.\n"
    )
    return "\n".join(lines)
