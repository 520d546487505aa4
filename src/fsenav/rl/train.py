"""Training the global policy with sb3-contrib's MaskablePPO (paper III.D).

Stages, top to bottom: config (:class:`TrainConfig`, presets) -> seeding and output folders ->
vectorised envs (``SubprocVecEnv`` of :class:`~fsenav.rl.global_env.GlobalPolicyEnv`, one per
worker, under ``VecMonitor``) -> model (new, or resumed from ``OUT/checkpoints/latest.zip``) ->
an optional behaviour-cloning warm start (:mod:`fsenav.rl.imitation`) -> ``learn`` with
:class:`TrainingCallback` (frame budget, progress bar, ``charts/*`` scalars,
checkpoints every K updates) -> final checkpoint, fp16 export (``OUT/policy.pt``) and learning
curves (``OUT/curves.png``).

Units: the budget ``frames`` counts low-level simulator steps (what the paper calls frames);
one PPO env step is one global step of up to 25 frames.

Output folder::

    OUT/config.json                      resolved TrainConfig
    OUT/checkpoints/latest.zip (+ .json) SB3 model (weights + optimiser) and the config
    OUT/checkpoints/state.json           frames_done, updates, runs (VecEnv-independent)
    OUT/checkpoints/u<updates>.zip/.json numbered checkpoints (the last ``keep`` kept)
    OUT/monitor/run<k>.monitor.csv       per-episode return, length, success, spl, frames
    OUT/logs/run<k>/                     TensorBoard events and progress.csv
    OUT/policy.pt                        fp16 export for LearnedFrontierSelector & co.
    OUT/curves.png                       learning curves
    OUT/imitation/                       oracle decisions and report of the warm start
"""

from __future__ import annotations

import base64
import io
import json
import pickle
import time
import zipfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import torch
from sb3_contrib import MaskablePPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecMonitor,
    VecNormalize,
)
from tqdm import tqdm

from fsenav.core.errors import FsenavError
from fsenav.io.atomic import write_json_atomic
from fsenav.policy.architecture import policy_class, policy_kwargs
from fsenav.policy.checkpoint import DEFAULT_MAX_MB, export_policy
from fsenav.policy.networks import PolicyNetConfig
from fsenav.policy.policy_io import Method
from fsenav.rl.curves import plot_learning_curves
from fsenav.rl.global_env import EpisodeSourceConfig, GlobalEnvConfig
from fsenav.rl.imitation import ImitationConfig, warm_start
from fsenav.rl.map_env import MapEnvConfig, PerceptionNoiseConfig, check_sim, make_env
from fsenav.sim.houses import UNNAMED_WORLD, canonical_world

Preset = Literal["paper", "cpu", "debug"]
MONITOR_KEYS = ("success", "spl", "episode_frames")


class TrainError(FsenavError):
    """A training run that cannot start or resume as asked."""


@dataclass(frozen=True)
class PPOConfig:
    """MaskablePPO hyper-parameters (``paper``: the reference implementation's defaults)."""

    learning_rate: float = 2.5e-5
    """Adam step size."""
    adam_eps: float = 1e-5
    """Adam epsilon."""
    clip_range: float = 0.2
    """PPO ratio clip."""
    n_epochs: int = 4
    """Passes over each rollout."""
    vf_coef: float = 0.5
    """Value-loss weight."""
    ent_coef: float = 0.001
    """Entropy bonus weight."""
    max_grad_norm: float = 0.5
    """Gradient clipping norm."""
    gamma: float = 0.99
    """Discount per global step."""
    gae_lambda: float = 0.95
    """GAE lambda. A decision's own reward (the metres its 25 steps gained towards the goal)
    is what tells frontiers apart; the later decisions' rewards summed into its advantage
    mostly undo a wrong turn (a walk back gains the same metres), so a lower lambda keeps
    more of the signal."""
    n_steps: int = 20
    """Global steps per env per rollout (paper: 20)."""
    num_minibatches: int = 2
    """Minibatches per epoch (batch = n_steps * workers / num_minibatches)."""
    normalize_reward: bool = False
    """Scale rewards by the running standard deviation of the discounted return (SB3's
    ``VecNormalize``, rewards only; the episode logs keep the raw return). The actor and critic
    share their trunk and the gradient norm is clipped, so a value loss of ~20 (returns ~10)
    otherwise outweighs the policy's gradient."""

    @classmethod
    def preset(cls, name: Preset) -> PPOConfig:
        """``paper`` (reference defaults), ``cpu`` (10x the step size for runs of ~1e5-1e6
        frames), ``debug`` (4-step rollouts)."""
        if name == "paper":
            return cls()
        if name == "cpu":
            return cls(learning_rate=2.5e-4)
        if name == "debug":
            return cls(learning_rate=2.5e-4, n_steps=4, num_minibatches=1)
        raise TrainError(f"unknown preset {name!r}; known: paper, cpu, debug")


@dataclass(frozen=True)
class TrainConfig:
    """One training run (saved as ``OUT/config.json`` and beside every checkpoint)."""

    method: Method = "fse"
    """``fse``, ``semexp`` or ``fse-no-frontier-map``."""
    preset: Preset = "cpu"
    """Named preset of env, network and PPO."""
    frames: int = 100_000
    """Budget of low-level frames over all workers (a resumed run continues up to it)."""
    workers: int = 2
    """Parallel envs, one subprocess each (1: in-process)."""
    out_dir: str = "runs/fse"
    """Output folder."""
    seed: int = 0
    """Seed of PPO, of the envs (worker k gets seed + k) and their episode order."""
    checkpoint_every: int = 10
    """Updates between checkpoints."""
    keep_checkpoints: int = 3
    """Numbered checkpoints kept (``latest`` always)."""
    device: str = "cpu"
    """Torch device of the learner (``cpu``, ``auto``, ``cuda:0``...)."""
    start_method: str = "forkserver"
    """Multiprocessing start method of the workers."""
    progress: bool = True
    """Show a progress bar."""
    export_max_mb: float = DEFAULT_MAX_MB
    """Size limit of the fp16 export."""
    env: GlobalEnvConfig = field(default_factory=GlobalEnvConfig)
    """The envs."""
    sim: str = "render"
    """The training world: ``render`` (:class:`~fsenav.rl.global_env.GlobalPolicyEnv`, the
    default for now: no policy has been trained on ``map`` yet) or ``map``
    (:class:`~fsenav.rl.map_env.MapLevelEnv`, no rendering)."""
    map_env: MapEnvConfig = field(default_factory=MapEnvConfig)
    """The map-level env's sweep (used with ``sim="map"``; a resumed run keeps the saved one)."""
    net: PolicyNetConfig = field(default_factory=PolicyNetConfig)
    """The network."""
    ppo: PPOConfig = field(default_factory=PPOConfig)
    """PPO."""
    imitation: ImitationConfig = field(default_factory=ImitationConfig)
    """Behaviour-cloning warm start from the oracle chooser before PPO (off by default)."""

    def __post_init__(self) -> None:
        check_sim(self.sim)
        if self.net.context_radii and self.method != "fse":
            raise TrainError(
                f"the candidate-context head reads the frontier channels, which {self.method} "
                "does not have; use it with --method fse"
            )

    @classmethod
    def from_preset(
        cls, method: Method, preset: Preset, episodes: EpisodeSourceConfig | None = None, **kw: Any
    ) -> TrainConfig:
        """A config whose env, network and PPO come from ``preset`` (paper, cpu, debug)."""
        env = GlobalEnvConfig.preset(preset, method)
        if episodes is not None:
            env = replace(env, episodes=episodes)
        net = PolicyNetConfig.preset(preset)
        return cls(
            method=method, preset=preset, env=env, net=net, ppo=PPOConfig.preset(preset), **kw
        )

    @property
    def out(self) -> Path:
        return Path(self.out_dir)

    @property
    def batch_size(self) -> int:
        return max(1, self.ppo.n_steps * self.workers // self.ppo.num_minibatches)

    def to_json(self) -> dict[str, Any]:
        """The resolved config as JSON-ready values."""
        doc: dict[str, Any] = json.loads(json.dumps(asdict(self), default=str))
        return doc


# --------------------------------------------------------------------------- state & paths


@dataclass
class TrainState:
    """Progress that outlives the processes: what ``--resume`` continues from."""

    frames_done: int = 0
    updates: int = 0
    runs: int = 0
    seconds: float = 0.0

    @classmethod
    def read(cls, path: Path) -> TrainState:
        return cls(**json.loads(path.read_text(encoding="utf-8")))


def _paths(out: Path) -> dict[str, Path]:
    ck = out / "checkpoints"
    return {
        "config": out / "config.json",
        "checkpoints": ck,
        "latest": ck / "latest.zip",
        "state": ck / "state.json",
        "monitor": out / "monitor",
        "logs": out / "logs",
        "export": out / "policy.pt",
        "curves": out / "curves.png",
    }


# --------------------------------------------------------------------------- envs & model


EnvFactories = list[Callable[[], gym.Env[Any, Any]]]
VecEnvClass = Callable[[EnvFactories], VecEnv]
"""What runs the envs, built from one factory per env like SB3's ``SubprocVecEnv``: the
default ``SubprocVecEnv`` (``DummyVecEnv`` for one worker), or
:class:`fsenav.rl.ray_vec_env.RayVecEnv` (Ray actors) with ``fsenav train --ray``."""


def make_vec_env(config: TrainConfig, seed: int, vec_env_cls: VecEnvClass | None = None) -> Any:
    """``VecMonitor(SubprocVecEnv([env] * workers))`` of world ``config.sim``, seeded ``seed + k``
    (``vec_env_cls`` in place of ``SubprocVecEnv`` when given), inside ``VecNormalize`` when
    :attr:`PPOConfig.normalize_reward`."""
    make = partial(make_env, config.env, config.sim, map_config=config.map_env)
    fns: EnvFactories = [make for _ in range(config.workers)]
    if vec_env_cls is not None:
        venv = vec_env_cls(fns)
    elif config.workers > 1:
        venv = SubprocVecEnv(fns, start_method=config.start_method)
    else:
        venv = DummyVecEnv(fns)
    venv.seed(seed)
    state = _paths(config.out)
    state["monitor"].mkdir(parents=True, exist_ok=True)
    run = len(list(state["monitor"].glob("run*.monitor.csv")))
    monitored = VecMonitor(
        venv, str(state["monitor"] / f"run{run:03d}"), info_keywords=MONITOR_KEYS
    )
    if not config.ppo.normalize_reward:
        return monitored
    return VecNormalize(monitored, norm_obs=False, norm_reward=True, gamma=config.ppo.gamma)


def reward_scale_state(venv: Any) -> dict[str, float] | None:
    """The running return statistics of a ``VecNormalize`` venv (``None`` without one)."""
    if not isinstance(venv, VecNormalize):
        return None
    rms = venv.ret_rms
    return {"mean": float(rms.mean), "var": float(rms.var), "count": float(rms.count)}


def restore_reward_scale(venv: Any, saved: dict[str, float] | None) -> None:
    """Put saved return statistics back into ``venv``'s ``VecNormalize`` (a resume scales
    rewards as the run did when it stopped)."""
    if isinstance(venv, VecNormalize) and saved is not None:
        venv.ret_rms.mean = np.array(saved["mean"], np.float64)
        venv.ret_rms.var = np.array(saved["var"], np.float64)
        venv.ret_rms.count = float(saved["count"])


def _new_model(config: TrainConfig, venv: Any) -> Any:
    ppo = config.ppo
    return MaskablePPO(
        policy_class(config.net),
        venv,
        learning_rate=ppo.learning_rate,
        n_steps=ppo.n_steps,
        batch_size=config.batch_size,
        n_epochs=ppo.n_epochs,
        gamma=ppo.gamma,
        gae_lambda=ppo.gae_lambda,
        clip_range=ppo.clip_range,
        ent_coef=ppo.ent_coef,
        vf_coef=ppo.vf_coef,
        max_grad_norm=ppo.max_grad_norm,
        policy_kwargs=policy_kwargs(config.net),
        seed=config.seed,
        device=config.device,
        verbose=0,
    )


class TrainingCallback(BaseCallback):
    """Frame budget, progress bar, ``charts/*`` scalars and checkpoints every K updates."""

    def __init__(self, config: TrainConfig, state: TrainState) -> None:
        super().__init__()
        self.config = config
        self.state = state
        self._rollouts = 0
        self._stop = False
        self._t0 = time.perf_counter()
        self._frames0 = state.frames_done
        self._bar: Any = None

    def _on_training_start(self) -> None:
        self._bar = tqdm(
            total=self.config.frames,
            initial=self.state.frames_done,
            unit="frame",
            desc=f"train {self.config.method}",
            disable=not self.config.progress,
        )

    def _on_step(self) -> bool:
        frames = sum(int(info.get("frames", 0)) for info in self.locals["infos"])
        self.state.frames_done += frames
        if self._bar is not None:
            self._bar.update(frames)
        if self.state.frames_done >= self.config.frames:
            self._stop = True
        return not self._stop

    def _on_rollout_start(self) -> None:
        if self._rollouts > 0:  # the previous rollout has been trained on
            self.state.updates += 1
            if self.state.updates % self.config.checkpoint_every == 0:
                save_checkpoint(self.model, self.config, self.state)
        self._rollouts += 1

    def _on_rollout_end(self) -> None:
        elapsed = time.perf_counter() - self._t0
        self.logger.record("charts/frames", self.state.frames_done)
        self.logger.record(
            "charts/frames_per_s", (self.state.frames_done - self._frames0) / elapsed
        )
        self.logger.record("charts/updates", self.state.updates)
        buffer = self.model.ep_info_buffer
        if buffer:
            self.logger.record(
                "charts/success_rate", float(np.mean([e["success"] for e in buffer]))
            )
            self.logger.record("charts/spl", float(np.mean([e["spl"] for e in buffer])))

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()
        self.state.seconds += time.perf_counter() - self._t0
        self._t0 = time.perf_counter()


def save_checkpoint(model: Any, config: TrainConfig, state: TrainState) -> Path:
    """Write ``latest.zip`` + ``u<updates>.zip``, their configs and ``state.json``."""
    paths = _paths(config.out)
    ck = paths["checkpoints"]
    ck.mkdir(parents=True, exist_ok=True)
    numbered = ck / f"u{state.updates:06d}.zip"
    doc = {**config.to_json(), "state": asdict(state)}
    scale = reward_scale_state(model.get_vec_normalize_env())
    if scale is not None:
        doc["reward_scale"] = scale
    for target in (paths["latest"], numbered):
        model.save(str(target))
        write_json_atomic(target.with_suffix(".json"), doc)
    write_json_atomic(paths["state"], asdict(state))
    old = sorted(ck.glob("u*.zip"))[: -config.keep_checkpoints]
    for path in old:
        path.unlink(missing_ok=True)
        path.with_suffix(".json").unlink(missing_ok=True)
    return paths["latest"]


_WINDOW_GLOBALS = frozenset(
    {
        ("collections", "deque"),
        ("numpy", "dtype"),
        ("numpy._core.multiarray", "scalar"),
        ("numpy.core.multiarray", "scalar"),
    }
)
"""What the pickled episode windows (deques of dicts of numpy scalars) may name, and no more."""


class _WindowUnpickler(pickle.Unpickler):
    """Unpickles SB3's ``ep_info_buffer`` / ``ep_success_buffer`` and refuses anything else."""

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _WINDOW_GLOBALS:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"{module}.{name} is not allowed in an episode window")


def _rebuilt_objects(path: Path, config: TrainConfig, venv: Any) -> dict[str, Any]:
    """Every pickled entry of the zip's ``data``, rebuilt without running its pickle.

    SB3 stores objects it cannot write as JSON as base64 cloudpickles, which would run any code
    a tampered zip holds. Classes, spaces and schedules are rebuilt from ``config`` and ``venv``
    exactly as :func:`_new_model` made them (``_setup_model`` wraps the schedules again), the
    last observation is dropped (SB3 resets the env on resume anyway) and the episode windows
    are read by :class:`_WindowUnpickler`.
    """
    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data").decode("utf-8"))
    rebuilt: dict[str, Any] = {
        "policy_class": policy_class(config.net),
        "policy_kwargs": policy_kwargs(config.net),
        "observation_space": venv.observation_space,
        "action_space": venv.action_space,
        "lr_schedule": config.ppo.learning_rate,
        "clip_range": config.ppo.clip_range,
        "rollout_buffer_class": None,
        "_last_obs": None,
        "_last_original_obs": None,  # kept by SB3 beside a VecNormalize
        "_last_episode_starts": None,
    }
    objects: dict[str, Any] = {}
    for key, item in data.items():
        if not (isinstance(item, dict) and ":serialized:" in item):
            continue
        if key in rebuilt:
            objects[key] = rebuilt[key]
        elif key in ("ep_info_buffer", "ep_success_buffer"):
            raw = base64.b64decode(item[":serialized:"])
            objects[key] = _WindowUnpickler(io.BytesIO(raw)).load()
        else:
            raise TrainError(f"{path}: holds a pickled {key!r} that resuming does not rebuild")
    return objects


def load_checkpoint(path: Path, config: TrainConfig, venv: Any) -> Any:
    """``MaskablePPO.load`` of ``path`` without unpickling code (tensors: weights_only).

    Raises:
        TrainError: the zip is truncated, tampered or was not written by :func:`save_checkpoint`
            (one line naming the file).
    """
    try:
        objects = _rebuilt_objects(path, config, venv)
        return MaskablePPO.load(str(path), env=venv, device=config.device, custom_objects=objects)
    except TrainError:
        raise
    except Exception as exc:  # zipfile, json, pickle and torch raise many types
        raise TrainError(
            f"{path}: unreadable or holds more than SB3 writes ({type(exc).__name__}); "
            "start a fresh run in another --out"
        ) from None


def _check_resume(config: TrainConfig) -> TrainState:
    paths = _paths(config.out)
    if not paths["latest"].exists() or not paths["state"].exists():
        raise TrainError(f"{paths['latest']}: nothing to resume (no checkpoint in {config.out})")
    saved = json.loads(paths["config"].read_text(encoding="utf-8"))
    for key in ("method", "preset"):
        if saved.get(key) != getattr(config, key):
            raise TrainError(
                f"{paths['config']}: the run was {key} {saved.get(key)!r}, not "
                f"{getattr(config, key)!r}; resume with the same --{key}"
            )
    saved_sim = saved.get("sim", "render")  # runs saved before the map-level env rendered
    if saved_sim != config.sim:
        raise TrainError(
            f"{paths['config']}: the run was trained with --sim {saved_sim}, not "
            f"{config.sim!r}; resume with --sim {saved_sim} or start a fresh run in another --out"
        )
    if bool(saved.get("net", {}).get("context_radii")) != bool(config.net.context_radii):
        flag = "with" if saved["net"]["context_radii"] else "without"
        raise TrainError(f"{paths['config']}: the run was made {flag} --candidate-context")
    _check_resume_world(saved, config, paths["config"])
    return TrainState.read(paths["state"])


def _check_resume_world(saved: dict[str, Any], config: TrainConfig, path: Path) -> None:
    """A resume of generated houses keeps the saved run's world: the default world changed
    (simple, then homes), and a run saved without a world name is the simple world's."""
    saved_episodes = saved.get("env", {}).get("episodes", {})
    if saved_episodes.get("dataset_dir") is not None or config.env.episodes.dataset_dir:
        return  # a dataset folder's manifest names its own world
    saved_world = str(saved_episodes.get("world", UNNAMED_WORLD))
    if canonical_world(saved_world) != canonical_world(config.env.episodes.world):
        raise TrainError(
            f"{path}: the run was trained in the {canonical_world(saved_world)} world, not "
            f"{config.env.episodes.world!r}; resume with --world {canonical_world(saved_world)}"
        )


def saved_ppo(config: TrainConfig) -> PPOConfig:
    """The :class:`PPOConfig` of the run saved in ``config.out`` (a resume keeps its rollout
    length, minibatches, step size and entropy weight whatever the command line says).

    Raises:
        TrainError: the saved field does not describe a PPOConfig (one line).
    """
    path = _paths(config.out)["config"]
    saved = json.loads(path.read_text(encoding="utf-8")).get("ppo")
    if saved is None:
        return config.ppo
    try:
        return PPOConfig(**saved)
    except TypeError as exc:
        raise TrainError(f"{path}: ppo is not a PPOConfig ({exc})") from None


def saved_map_env(config: TrainConfig) -> MapEnvConfig:
    """The :class:`MapEnvConfig` of the run saved in ``config.out`` (what a resume keeps).

    Runs saved before the field existed get the defaults; a saved one from before
    :attr:`MapEnvConfig.rebuild_near_m` existed keeps planning without the near check.

    Raises:
        TrainError: the saved field does not describe a MapEnvConfig (one line).
    """
    path = _paths(config.out)["config"]
    saved = json.loads(path.read_text(encoding="utf-8")).get("map_env")
    if saved is None:
        return MapEnvConfig()
    try:
        fields = dict(saved)
        fields.setdefault("rebuild_near_m", None)  # saved before the near check existed
        noise = PerceptionNoiseConfig(**fields.pop("noise", {}))
        if "see_through_categories" in fields:
            fields["see_through_categories"] = tuple(fields["see_through_categories"])
        return MapEnvConfig(**fields, noise=noise)
    except (TypeError, ValueError, FsenavError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise TrainError(f"{path}: map_env is not a MapEnvConfig ({first})") from None


def _warm_start(model: Any, config: TrainConfig) -> None:
    """Clone the oracle into the fresh model (:mod:`fsenav.rl.imitation`); prints its figures."""
    report = warm_start(
        model.policy,
        config.env,
        config.imitation,
        config.ppo.gamma,
        config.out / "imitation",
        config.workers,
        config.seed,
        config.progress,
    )
    ranked = config.env.io.uses_frontier_actions
    top1 = f" vs always-top-1 {report.top1_accuracy:.3f}" if ranked else ""
    top1_regret = f"top-1 {report.top1_regret_m:.2f} m, " if ranked else ""
    print(
        f"imitation: {report.decisions} oracle decisions ({report.frames} frames); held-out "
        f"accuracy {report.accuracy:.3f}{top1}; regret {report.regret_m:.2f} m vs "
        f"{top1_regret}random {report.random_regret_m:.2f} m",
        flush=True,
    )


def train(
    config: TrainConfig, resume: bool = False, vec_env_cls: VecEnvClass | None = None
) -> TrainState:
    """Train (or continue) until ``config.frames`` frames; returns the final state.

    ``vec_env_cls`` runs the rollouts' envs (:data:`VecEnvClass`; default: subprocesses); the
    checkpoints and their resume do not depend on it.
    """
    torch.set_num_threads(1)
    paths = _paths(config.out)
    if not resume and paths["latest"].exists():
        raise TrainError(f"{paths['latest']} exists; pass --resume or choose another --out")
    state = _check_resume(config) if resume else TrainState()
    if resume:
        config = replace(config, map_env=saved_map_env(config), ppo=saved_ppo(config))
    config.out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(paths["config"], config.to_json())
    venv = make_vec_env(config, config.seed + 1000 * state.runs, vec_env_cls)
    try:
        if resume:
            model = load_checkpoint(paths["latest"], config, venv)
            saved = json.loads(paths["latest"].with_suffix(".json").read_text(encoding="utf-8"))
            restore_reward_scale(venv, saved.get("reward_scale"))
        else:
            model = _new_model(config, venv)
            if config.imitation.decisions > 0:
                _warm_start(model, config)
                save_checkpoint(model, config, state)
        log_dir = paths["logs"] / f"run{state.runs:03d}"
        model.set_logger(configure(str(log_dir), ["csv", "tensorboard"]))
        state.runs += 1
        if state.frames_done < config.frames:
            model.learn(
                total_timesteps=10**12,
                callback=TrainingCallback(config, state),
                reset_num_timesteps=not resume,
            )
        save_checkpoint(model, config, state)
        export_policy(
            model.policy,
            config.env.io,
            config.net,
            paths["export"],
            config.to_json(),
            config.export_max_mb,
        )
    finally:
        venv.close()

    plot_learning_curves(config.out)
    return state
