"""`fsenav train --ray`: a VecEnv of Ray actors behaves as SB3's own VecEnvs, and a 2-actor
training run checkpoints, resumes and learns what the same run without Ray learns."""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Iterator
from functools import partial
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.vec_env import DummyVecEnv

from fsenav.cli import main
from fsenav.cluster.session import LOCAL, ray_session
from fsenav.rl.ray_vec_env import RayVecEnv, train_on_ray
from fsenav.rl.train import TrainConfig, train
from simple_world import debug_train


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """One local Ray of 2 CPUs for the module (training uses an open session as it is)."""
    with ray_session(LOCAL, num_cpus=2):
        yield


def test_actors_step_reset_and_answer_like_dummy_vec_env(local_ray: None) -> None:
    """Two CartPoles seeded 7 and 8, 80 steps of the same random actions: observations,
    rewards, dones, automatic resets (terminal observations) and attribute calls equal
    DummyVecEnv's."""
    fns = [partial(gym.make, "CartPole-v1") for _ in range(2)]
    ours, theirs = RayVecEnv(fns), DummyVecEnv(fns)
    for venv in (ours, theirs):
        venv.seed(7)
    assert np.array_equal(ours.reset(), theirs.reset())
    actions = np.random.default_rng(0).integers(0, 2, size=(80, 2))
    ends = 0
    for step in actions:
        obs_a, rew_a, done_a, info_a = ours.step(step)
        obs_b, rew_b, done_b, info_b = theirs.step(step)
        assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
        assert np.array_equal(done_a, done_b)
        for k in np.flatnonzero(done_a):
            ends += 1
            term_a, term_b = info_a[k]["terminal_observation"], info_b[k]["terminal_observation"]
            assert np.array_equal(term_a, term_b)
            assert info_a[k]["TimeLimit.truncated"] == info_b[k]["TimeLimit.truncated"]
    assert ends >= 4
    assert ours.get_attr("spec", indices=[1])[0].id == "CartPole-v1"
    assert ours.has_attr("np_random") and not ours.has_attr("action_masks")
    ours.set_attr("my_flag", 3, indices=0)
    assert ours.get_attr("my_flag", indices=[0]) == [3]
    assert ours.env_method("get_wrapper_attr", "my_flag", indices=0) == [3]
    assert ours.env_is_wrapped(gym.Wrapper) == theirs.env_is_wrapped(gym.Wrapper)
    ours.close()
    theirs.close()


def _config(out: Path, frames: int) -> TrainConfig:
    return debug_train(
        "fse",
        frames=frames,
        workers=2,
        out_dir=str(out),
        checkpoint_every=1,
        progress=False,
    )


def _policy_weights(checkpoint: Path) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(checkpoint) as zf:
        doc: dict[str, torch.Tensor] = torch.load(
            io.BytesIO(zf.read("policy.pth")), weights_only=True
        )
    return doc


@pytest.fixture(scope="module")
def ray_run(local_ray: None, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """150 frames with 2 actors, then `fsenav train --ray --resume` up to 300 frames."""
    out = tmp_path_factory.mktemp("ray_train")
    state = train_on_ray(_config(out, 150))
    assert state.frames_done >= 150 and state.updates >= 1 and state.runs == 1
    (out / "first_run.zip").write_bytes((out / "checkpoints" / "latest.zip").read_bytes())
    args = ["train", "--method", "fse", "--preset", "debug", "--frames", "300", "--workers", "2"]
    args += ["--checkpoint-every", "1", "--no-progress", "--out", str(out), "--resume", "--ray"]
    args += ["--world", "simple"]  # the run's (a resume keeps its world)
    assert main(args) == 0
    return out


def test_two_actor_run_checkpoints_and_resumes(ray_run: Path) -> None:
    """The Ray run writes what a subprocess run writes (checkpoint + config, state, monitor
    files and logs of both runs, fp16 export) and the resume continued its counters."""
    state = json.loads((ray_run / "checkpoints" / "state.json").read_text())
    first = json.loads((ray_run / "checkpoints" / "latest.json").read_text())
    assert state["runs"] == 2 and state["frames_done"] >= 300 and state["updates"] >= 2
    assert first["method"] == "fse" and first["workers"] == 2
    assert len(list((ray_run / "monitor").glob("run*.monitor.csv"))) == 2
    assert len(list((ray_run / "logs").glob("run*/events.out.tfevents*"))) == 2
    assert (ray_run / "policy.pt").stat().st_size > 1000


def test_actors_train_the_weights_of_in_process_envs(ray_run: Path, tmp_path: Path) -> None:
    """Same config and seed with the two envs in this process (DummyVecEnv): the first run's
    checkpoint holds exactly the same policy weights, so the rollouts were the same."""
    train(_config(tmp_path, 150), vec_env_cls=DummyVecEnv)
    ours = _policy_weights(ray_run / "first_run.zip")
    theirs = _policy_weights(tmp_path / "checkpoints" / "latest.zip")
    assert ours.keys() == theirs.keys()
    assert all(torch.equal(ours[k], theirs[k]) for k in ours)
