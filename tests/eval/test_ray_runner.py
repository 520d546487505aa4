"""`fsenav eval --ray`: episodes as Ray tasks on a local Ray of 2 CPUs give the records of
`--workers 2`, re-run a chunk whose worker was killed, and resume like the process pool."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from fsenav.cli import main
from fsenav.cluster.session import LOCAL, ray_session
from fsenav.core.observations import CameraConfig
from fsenav.eval.ray_runner import run_evaluation_on_ray
from fsenav.eval.runner import EPISODES_FILE, EvalConfig, read_done, run_evaluation
from fsenav.sim.episodes import load_split, write_episode_file

DATASET = Path(__file__).resolve().parents[2] / "data" / "objectnav"
SCENES = ("house_1000000.glb", "house_1000001.glb", "house_1000002.glb")
"""Three scenes, two short episodes each: three chunks for two workers."""


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """One local Ray of 2 CPUs for the module (the runner uses an open session as it is)."""
    with ray_session(LOCAL, num_cpus=2):
        yield


@pytest.fixture(scope="module")
def split_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A val split of the two shortest episodes of each of :data:`SCENES`."""
    episodes = load_split(DATASET, "val")
    split = tmp_path_factory.mktemp("tiny") / "val"
    (split / "content").mkdir(parents=True)
    manifest = json.loads((DATASET / "val" / "scenes.json").read_text())
    for scene in SCENES:
        mine = sorted(
            (e for e in episodes if e.scene_id == scene), key=lambda e: e.info.geodesic_distance
        )[:2]
        write_episode_file(split / "content" / scene.replace(".glb", ".json.gz"), mine)
    manifest["scenes"] = {
        s.replace(".glb", ""): manifest["scenes"][s.replace(".glb", "")] for s in SCENES
    }
    (split / "scenes.json").write_text(json.dumps(manifest))
    (split / "val.json.gz").write_bytes((DATASET / "val" / "val.json.gz").read_bytes())
    return split


def _config(split: Path, out: Path) -> EvalConfig:
    return EvalConfig(
        "frontier",
        str(split),
        out,
        workers=2,
        seg="gt",
        camera=CameraConfig(width_px=160, height_px=120),
        seed=3,
    )


def _records(out: Path) -> dict[str, dict[str, Any]]:
    """The JSONL's records by episode id, without the wall time (the one field that varies)."""
    records = read_done(out / EPISODES_FILE)
    return {r["episode_id"]: {k: v for k, v in r.items() if k != "seconds"} for r in records}


@pytest.fixture(scope="module")
def pool_records(split_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """What `--workers 2` (spawned processes) writes for the tiny split."""
    out = tmp_path_factory.mktemp("pool")
    run_evaluation(_config(split_dir, out), progress=False)
    return _records(out)


def test_ray_tasks_write_the_records_of_two_worker_processes(
    local_ray: None, split_dir: Path, pool_records: dict[str, Any], tmp_path: Path
) -> None:
    """Same seed, same six episodes: every record field but `seconds` equals `--workers 2`'s,
    and the summary's metrics too."""
    summary = run_evaluation_on_ray(_config(split_dir, tmp_path), progress=False)
    assert len(pool_records) == 6
    assert _records(tmp_path) == pool_records
    pool_summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["episodes"] == 6 and summary["success"] == pool_summary["success"]


def _descendants_running(task: str) -> list[int]:
    """Pids of this process's descendants whose title is Ray's `ray::<task>` (running it)."""

    def parent(pid: int) -> int:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[1])

    me, found = os.getpid(), []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/cmdline", "rb") as f:
                title = f.read().split(b"\0")[0].strip()
            pid = int(name)
            while pid > 1 and pid != me:
                pid = parent(pid)
        except (OSError, ValueError, IndexError):
            continue
        if pid == me and title == f"ray::{task}".encode():
            found.append(int(name))
    return found


def test_a_worker_killed_mid_chunk_has_its_chunk_run_again(
    local_ray: None, split_dir: Path, pool_records: dict[str, Any], tmp_path: Path
) -> None:
    """SIGKILL to a Ray worker while it runs a chunk: Ray runs the chunk again elsewhere and
    the JSONL ends with each of the six episodes once, records equal to `--workers 2`'s."""
    killed: list[int] = []
    stop = threading.Event()

    def kill_first_busy_worker() -> None:
        while not stop.is_set() and not killed:
            for pid in _descendants_running("_chunk_task"):
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                break
            time.sleep(0.05)

    watcher = threading.Thread(target=kill_first_busy_worker, daemon=True)
    watcher.start()
    try:
        run_evaluation_on_ray(_config(split_dir, tmp_path), progress=False)
    finally:
        stop.set()
        watcher.join()
    assert len(killed) == 1
    lines = (tmp_path / EPISODES_FILE).read_text().splitlines()
    assert len(lines) == 6
    assert _records(tmp_path) == pool_records


def test_cli_eval_ray_resumes_its_jsonl(local_ray: None, split_dir: Path, tmp_path: Path) -> None:
    """`fsenav eval --ray` (random walk): 2 episodes, then all 6 with the first two skipped;
    a third run adds nothing."""
    args = ["eval", "--method", "random-walk", "--split", str(split_dir), "--out", str(tmp_path)]
    assert main([*args, "--episodes", "2", "--ray"]) == 0
    first = (tmp_path / EPISODES_FILE).read_text().splitlines()
    assert len(first) == 2
    assert main([*args, "--ray"]) == 0
    lines = (tmp_path / EPISODES_FILE).read_text().splitlines()
    assert lines[:2] == first and len({json.loads(x)["episode_id"] for x in lines}) == 6
    assert main([*args, "--ray"]) == 0
    assert len((tmp_path / EPISODES_FILE).read_text().splitlines()) == 6
    assert json.loads((tmp_path / "summary.json").read_text())["episodes"] == 6


def test_an_episode_error_reaches_the_driver_unwrapped(
    local_ray: None, split_dir: Path, tmp_path: Path
) -> None:
    """A user error raised inside a task (a missing policy checkpoint) is the driver's
    FsenavError with the worker's one-line message, not Ray's wrapped traceback."""
    from fsenav.policy.checkpoint import PolicyCheckpointError

    config = replace(_config(split_dir, tmp_path), method="fse", checkpoint=tmp_path / "no.pt")
    with pytest.raises(PolicyCheckpointError, match=r"no\.pt") as err:
        run_evaluation_on_ray(config, progress=False)
    assert "\n" not in str(err.value)
