"""``fsenav train --ray [ADDRESS]``: PPO's rollout envs as Ray actors, the learner on the driver.

:class:`RayVecEnv` is a stable-baselines3 ``VecEnv`` whose envs each live in one Ray actor
(one CPU), wherever the cluster places it; the driver process keeps the MaskablePPO learner,
the rollout buffer, the monitor files and the checkpoints, exactly as with ``SubprocVecEnv``.
An actor answers the same requests as a ``SubprocVecEnv`` worker (step with automatic reset,
reset with a seed, ``action_masks`` and other env methods, attributes), so for the same seeds
the rollouts, and the checkpoints trained on them, are those of ``SubprocVecEnv``.

An actor that dies (its node lost) ends the run with Ray's error; ``--resume`` continues from
the last checkpoint, as after any interrupted run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import ray
from gymnasium import spaces
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from fsenav.cluster.session import LOCAL, ray_session
from fsenav.rl.train import TrainConfig, TrainState, train


@ray.remote(num_cpus=1)
class _EnvActor:
    """One env in its own Ray worker process; each method is one request of the driver."""

    def __init__(self, env_fn: Callable[[], gym.Env[Any, Any]]) -> None:
        self.env = env_fn()

    def spaces(self) -> tuple[spaces.Space[Any], spaces.Space[Any]]:
        return self.env.observation_space, self.env.action_space

    def reset(self, seed: int | None, options: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        return self.env.reset(seed=seed, **({"options": options} if options else {}))

    def step(self, action: Any) -> tuple[Any, Any, bool, dict[str, Any], dict[str, Any]]:
        """SB3's step: on the episode's end the last observation goes into ``info`` and the
        env is reset (its first observation is returned, its reset info last)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        done = terminated or truncated
        info["TimeLimit.truncated"] = truncated and not terminated
        reset_info: dict[str, Any] = {}
        if done:
            info["terminal_observation"] = obs
            obs, reset_info = self.env.reset()
        return obs, reward, done, info, reset_info

    def call(self, name: str, args: Sequence[Any], kwargs: dict[str, Any]) -> Any:
        return self.env.get_wrapper_attr(name)(*args, **kwargs)

    def get_attr(self, name: str) -> Any:
        return self.env.get_wrapper_attr(name)

    def has_attr(self, name: str) -> bool:
        try:
            self.env.get_wrapper_attr(name)
        except AttributeError:
            return False
        return True

    def set_attr(self, name: str, value: Any) -> None:
        setattr(self.env, name, value)

    def is_wrapped(self, wrapper_class: type[gym.Wrapper[Any, Any, Any, Any]]) -> bool:
        return is_wrapped(self.env, wrapper_class)

    def render(self) -> Any:
        return self.env.render()

    def close(self) -> None:
        self.env.close()


def _stack(observations: Sequence[Any], space: spaces.Space[Any]) -> VecEnvObs:
    """One array per key (Dict spaces) or one array, the env index first."""
    if isinstance(space, spaces.Dict):
        return {key: np.stack([obs[key] for obs in observations]) for key in space.spaces}
    return np.stack(observations)


class RayVecEnv(VecEnv):
    """A ``VecEnv`` of Ray actors, one env each, built from one factory per env.

    Args:
        env_fns: picklable factories (e.g. ``partial(make_global_env, config)``), called inside
            the actors; needs an open Ray session (:func:`fsenav.cluster.session.ray_session`).
    """

    def __init__(self, env_fns: list[Callable[[], gym.Env[Any, Any]]]) -> None:
        self.actors = [_EnvActor.remote(fn) for fn in env_fns]  # type: ignore[attr-defined]
        self.closed = False
        self._pending: list[Any] = []
        observation_space, action_space = ray.get(self.actors[0].spaces.remote())
        super().__init__(len(env_fns), observation_space, action_space)

    def _targets(self, indices: VecEnvIndices) -> list[Any]:
        return [self.actors[i] for i in self._get_indices(indices)]

    def reset(self) -> VecEnvObs:
        calls = [
            actor.reset.remote(self._seeds[k], self._options[k])
            for k, actor in enumerate(self.actors)
        ]
        obs, infos = zip(*ray.get(calls), strict=True)
        self.reset_infos = list(infos)
        self._reset_seeds()
        self._reset_options()
        return _stack(obs, self.observation_space)

    def step_async(self, actions: np.ndarray) -> None:
        self._pending = [
            actor.step.remote(action) for actor, action in zip(self.actors, actions, strict=True)
        ]

    def step_wait(self) -> VecEnvStepReturn:
        results = ray.get(self._pending)
        self._pending = []
        obs, rewards, dones, infos, reset_infos = zip(*results, strict=True)
        self.reset_infos = list(reset_infos)
        return (
            _stack(obs, self.observation_space),
            np.stack(rewards),
            np.stack(dones),
            list(infos),
        )

    def close(self) -> None:
        if self.closed:
            return
        if self._pending:
            ray.get(self._pending)
        ray.get([actor.close.remote() for actor in self.actors])
        for actor in self.actors:
            ray.kill(actor)
        self.closed = True

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(ray.get([actor.render.remote() for actor in self.actors]))

    def has_attr(self, attr_name: str) -> bool:
        return all(ray.get([actor.has_attr.remote(attr_name) for actor in self.actors]))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return list(ray.get([a.get_attr.remote(attr_name) for a in self._targets(indices)]))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        ray.get([a.set_attr.remote(attr_name, value) for a in self._targets(indices)])

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        calls = [
            a.call.remote(method_name, method_args, method_kwargs) for a in self._targets(indices)
        ]
        return list(ray.get(calls))

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper[Any, Any, Any, Any]], indices: VecEnvIndices = None
    ) -> list[bool]:
        return list(ray.get([a.is_wrapped.remote(wrapper_class) for a in self._targets(indices)]))


def train_on_ray(config: TrainConfig, address: str = LOCAL, resume: bool = False) -> TrainState:
    """:func:`fsenav.rl.train.train` with ``config.workers`` envs as Ray actors.

    Args:
        config: the run (checkpoints, resume and outputs as without Ray).
        address: the cluster (:func:`fsenav.cluster.session.ray_session`); :data:`LOCAL` starts a
            Ray of ``config.workers`` CPUs, one per actor.
        resume: continue ``OUT/checkpoints/latest.zip`` (made with or without Ray).

    Raises:
        ClusterUnreachableError: nothing answers at ``address`` (before ``OUT`` is touched).
    """
    with ray_session(address, num_cpus=config.workers):
        return train(config, resume, vec_env_cls=RayVecEnv)
