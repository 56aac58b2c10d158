"""Seeded evaluation of a policy on lim2n/Nav-v0: success, collision and timeout rates."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lim2n  # noqa: F401  (registers the envs)
from lim2n.envs.config import EnvConfig
from lim2n.policies import GapFollower

Policy = Callable[[Any], np.ndarray]


def load_policy(name: str, env: gym.Env[Any, Any]) -> Policy:
    """``gap`` (the reactive baseline), ``random``, or a path to an SB3 SAC ``.zip``."""
    if name == "gap":
        return GapFollower.for_env(env)
    if name == "random":
        return lambda obs: env.action_space.sample()
    path = Path(name)
    if path.suffix != ".zip" or not path.is_file():
        raise ValueError(f"policy {name!r}: use 'gap', 'random' or an existing SB3 model .zip")
    from lim2n.policies.sac import _import_sb3

    model = _import_sb3().SAC.load(path, device="cpu")

    def act(obs: Any) -> np.ndarray:
        action, _ = model.predict(obs, deterministic=True)
        return np.asarray(action)

    return act


def run_env_config(model: Path) -> EnvConfig | None:
    """The env config a model was trained with, from its run folder's ``config.yaml``."""
    for folder in (model.parent, model.parent.parent):
        if (folder / "config.yaml").is_file():
            from lim2n.policies.sac import TrainConfig

            return TrainConfig.load(folder / "config.yaml").env
    return None


def evaluate(
    policy: str,
    config: EnvConfig | dict[str, Any] | str | None = None,
    episodes: int = 20,
    seed: int = 0,
) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes (seeds ``seed``, ``seed + 1``, ...) and summarise."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if config is None and policy.endswith(".zip"):
        config = run_env_config(Path(policy))
    env = gym.make("lim2n/Nav-v0", config=EnvConfig.load(config))
    env.action_space.seed(seed)
    act = load_policy(policy, env)
    dt = float(env.unwrapped.config.dt)  # type: ignore[attr-defined]
    outcomes: list[str] = []
    times: list[float] = []
    lengths: list[float] = []
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        steps, path = 0, 0.0
        prev = env.unwrapped.robot.position  # type: ignore[attr-defined]
        while True:
            obs, _, terminated, truncated, info = env.step(act(obs))
            steps += 1
            pos = env.unwrapped.robot.position  # type: ignore[attr-defined]
            path += math.dist(prev, pos)
            prev = pos
            if terminated or truncated:
                break
        outcome = (
            "success" if info["is_success"] else "collision" if info["collision"] else "timeout"
        )
        outcomes.append(outcome)
        if outcome == "success":
            times.append(steps * dt)
            lengths.append(path)
    env.close()
    n = len(outcomes)
    return {
        "policy": policy,
        "episodes": n,
        "seed": seed,
        "success_rate": outcomes.count("success") / n,
        "collision": outcomes.count("collision") / n,
        "timeout": outcomes.count("timeout") / n,
        "time_to_goal_s": float(np.mean(times)) if times else None,
        "path_length_m": float(np.mean(lengths)) if lengths else None,
        "outcomes": outcomes,
    }
