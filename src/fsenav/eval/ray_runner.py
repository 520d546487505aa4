"""``fsenav eval --ray [ADDRESS]``: the evaluation's episodes as Ray tasks on a cluster.

The same run as :func:`fsenav.eval.runner.run_evaluation` with its process pool swapped for Ray:
one task per chunk of up to five episodes of one scene (:func:`~fsenav.eval.runner.
_pending_chunks`), each calling :func:`~fsenav.eval.runner.run_chunk_in_worker`, so a Ray worker
process keeps its env, agent and scene caches from one chunk to the next as a pool worker does.
Records come back to the driver as chunks finish and only the driver writes
``OUT/episodes.jsonl`` (resumable, same progress bar). Episode seeds depend on the run seed and
the episode id only, so the records equal those of ``--workers N`` but for ``seconds``.

A task whose worker process dies (killed, out of memory, its node lost) is run again by Ray, up
to :data:`TASK_RETRIES` times; the episodes it had finished are run again with it, to the same
records. An exception raised by the episode code itself is not retried: it ends the run.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, Final

import ray
from ray.exceptions import RayTaskError

from fsenav.cluster.session import LOCAL, ray_session
from fsenav.core.errors import FsenavError
from fsenav.eval.runner import EvalConfig, run_chunk_in_worker, run_evaluation

TASK_RETRIES: Final[int] = 3
"""Re-runs of a chunk whose worker died (Ray's ``max_retries``)."""


@ray.remote(num_cpus=1, max_retries=TASK_RETRIES)
def _chunk_task(
    config: EvalConfig, dataset_dir: str, split: str, indices: Sequence[int]
) -> list[dict[str, Any]]:
    return run_chunk_in_worker(config, dataset_dir, split, indices)


def ray_results(
    config: EvalConfig, dataset_dir: Path, split: str, chunks: list[list[int]]
) -> Iterator[list[dict[str, Any]]]:
    """:data:`~fsenav.eval.runner.ChunkResults` of Ray tasks, one per chunk, in the order they
    finish. Tasks still pending when the caller stops (an error, Ctrl-C) are cancelled.

    Raises:
        FsenavError: the one an episode raised (bad checkpoint, malformed scene), unwrapped.
    """
    pending = [_chunk_task.remote(config, str(dataset_dir), split, chunk) for chunk in chunks]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                yield ray.get(done[0])
            except RayTaskError as err:
                if isinstance(err.cause, FsenavError):
                    raise err.cause from None
                raise
    finally:
        for ref in pending:
            ray.cancel(ref)


def run_evaluation_on_ray(
    config: EvalConfig, address: str = LOCAL, progress: bool = True
) -> dict[str, Any]:
    """:func:`~fsenav.eval.runner.run_evaluation` with the episodes as Ray tasks.

    Args:
        config: the run; ``config.workers`` is the CPU count of a local Ray (``address`` =
            :data:`~fsenav.cluster.session.LOCAL`), a cluster runs as many tasks as it has CPUs.
        address: the cluster (:func:`fsenav.cluster.session.ray_session`).
        progress: show the progress bar.

    Raises:
        ClusterUnreachableError: nothing answers at ``address`` (before ``OUT`` is touched).
    """
    with ray_session(address, num_cpus=config.workers):
        return run_evaluation(config, progress, results=ray_results)
