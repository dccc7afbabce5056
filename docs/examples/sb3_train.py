"""Train a stable-baselines3 algorithm on a dexspec spec, then evaluate it with dexspec's own protocol.

Usage (needs the optional extra: pip install -e '.[sb3]'):

    python docs/examples/sb3_train.py specs/valve_npg.yaml --algo PPO --steps 200000 --envs 16 [KEY=VALUE ...]

Training runs on ``DexspecVectorEnv`` (one batched simulator, not one process per environment) through the small
SB3 ``VecEnv`` adapter below. The evaluation is the one `dexspec run` logs every iteration: ``evaluation.rollouts``
deterministic episodes of the spec's horizon on a fresh task (``dexspec.runtime.sampler.collect``), success by the
spec's criterion, "trained" when every rollout succeeds (10/10 for the shipped specs). It prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from dexspec.compile.gym_vector import DexspecVectorEnv


class SB3VecEnv(VecEnv):
    """stable-baselines3's VecEnv interface over a gymnasium vector env in SAME_STEP auto-reset mode (SB3 expects
    ``dones`` with the next episode's observation and the last one in ``info["terminal_observation"]``)."""

    def __init__(self, env: DexspecVectorEnv):
        if env.autoreset_mode.value != "SameStep":
            raise ValueError("SB3VecEnv needs DexspecVectorEnv(..., autoreset_mode='SameStep')")
        self.env = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None
        self._seed: int | None = None

    def reset(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, reward, terminated, truncated, info = self.env.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in range(self.num_envs):
            if dones[i]:
                infos[i]["terminal_observation"] = info["final_obs"][i]
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                infos[i]["is_success"] = bool(info["success"][i])
        return obs, reward.astype(np.float32), dones, infos

    def seed(self, seed: int | None = None):
        self._seed = seed
        return [seed] * self.num_envs

    def close(self) -> None:
        self.env.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.env, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        return [getattr(self.env, method_name)(*args, **kwargs)] * len(self._get_indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))


class SB3Actor:
    """The trained model in the shape dexspec's sampler calls (``act(obs, generator, deterministic)``)."""

    def __init__(self, model):
        self.model = model

    def act(self, obs: torch.Tensor, generator, deterministic: bool) -> torch.Tensor:
        action, _ = self.model.predict(obs.numpy(), deterministic=deterministic)
        return torch.from_numpy(np.asarray(action, dtype=np.float64))


def evaluate(spec, model, seed: int = 0) -> dict[str, Any]:
    """dexspec's evaluation protocol (what `dexspec run` logs as eval_success / trained)."""
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.sampler import collect

    n = spec.evaluation.rollouts
    task = make_task(spec, n)
    try:
        ro = collect(task, SB3Actor(model), n, spec.algorithm.horizon, seed=seed, deterministic=True, generator=None)
        rnd = collect(task, None, n, spec.algorithm.horizon, seed=seed, deterministic=False, generator=None,
                      rng=np.random.default_rng(seed))  # fmt: skip
    finally:
        task.close()
    return {
        "rollouts": n,
        "success_rate": float(ro.success.mean()),
        "trained": bool(ro.success.all()),
        "return_mean": float(ro.returns.mean()),
        "random_return_mean": float(rnd.returns.mean()),
    }


def main(argv: list[str] | None = None) -> int:
    import stable_baselines3

    from dexspec.schema.loader import load_spec

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec")
    parser.add_argument("overrides", nargs="*", help="KEY=VALUE overrides, as for dexspec run")
    parser.add_argument("--algo", default="PPO", help="a stable-baselines3 algorithm for Box actions: PPO, SAC, ...")
    parser.add_argument("--steps", type=int, default=200_000, help="training env steps")
    parser.add_argument("--envs", type=int, default=16, help="environments in the batched simulator")
    parser.add_argument("--threads", type=int, default=2, help="simulation threads")
    args = parser.parse_intermixed_args(argv)

    spec = load_spec(args.spec, args.overrides, require_demos=False)
    env = SB3VecEnv(DexspecVectorEnv(spec, args.envs, num_threads=args.threads, autoreset_mode="SameStep"))
    algo = getattr(stable_baselines3, args.algo)
    kwargs: dict[str, Any] = {"gamma": spec.algorithm.gamma, "seed": spec.seed, "device": "cpu", "verbose": 0}
    if args.algo in ("PPO", "A2C"):
        kwargs["n_steps"] = spec.algorithm.horizon  # one batch = one episode of every environment
    if args.algo == "PPO":
        kwargs["batch_size"] = min(64, spec.algorithm.horizon * args.envs)
    model = algo("MlpPolicy", env, **kwargs)
    model.learn(total_timesteps=args.steps)
    result = {"spec": spec.name, "algorithm": args.algo, "env_steps": int(model.num_timesteps)}
    result.update(evaluate(spec, model, seed=spec.seed))
    env.close()
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
