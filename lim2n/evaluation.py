"""Seeded evaluation of a policy on lim2n/Nav-v0: success, collision and timeout rates."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import lim2n  # noqa: F401  (registers the envs)
from lim2n.config import ConfigError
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


def run_episode(
    env: gym.Env[Any, Any],
    act: Policy,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One episode of ``act`` in ``env``: the outcome, the failure flags, the path, and the
    social and following metrics."""
    obs, info = env.reset(seed=seed, options=options)
    u: Any = env.unwrapped
    steps, path, intrusions = 0, 0.0, 0
    min_ped = math.inf
    vip: list[float] = []
    prev = u.robot.position
    truncated = False
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        steps += 1
        pos = u.robot.position
        path += math.dist(prev, pos)
        prev = pos
        min_ped = min(min_ped, float(info["pedestrian_distance"]))
        intrusions += bool(info["personal_space_intrusion"])
        if math.isfinite(info["vip_distance"]):
            vip.append(float(info["vip_distance"]))
        if terminated or truncated:
            break
    return {
        "seed": seed,
        "task": info["task"],
        "success": bool(info["is_success"]),
        "completed": bool(info["task_completed"]),
        "collision": bool(info["collision"]),
        "collision_pedestrian": bool(info["collision_pedestrian"]),
        "alpha": bool(info["touched_potential_obstacle"]),
        "beta": bool(info["entered_safety_zone"]),
        "gamma": bool(info["missed_waypoint"]),
        "timeout": bool(truncated and not info["collision"]),
        "time_s": steps * float(u.config.dt),
        "path_m": path,
        "min_pedestrian_distance": min_ped,
        "intrusion_share": intrusions / steps,
        "follow_band_fraction": float(info["follow_band_fraction"]),
        "mean_vip_distance": float(np.mean(vip)) if vip else None,
    }


RATE_KEYS = (
    "success",
    "completed",
    "collision",
    "collision_pedestrian",
    "alpha",
    "beta",
    "gamma",
    "timeout",
)


def summarise(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Rates in [0, 1] over ``episodes``, and time and path length of the successful ones."""
    n = len(episodes)
    out: dict[str, Any] = {"episodes": n}
    for key in RATE_KEYS:
        out["success_rate" if key == "success" else key] = (
            sum(e[key] for e in episodes) / n if n else 0.0
        )
    ok = [e for e in episodes if e["success"]]
    out["time_to_goal_s"] = float(np.mean([e["time_s"] for e in ok])) if ok else None
    out["path_length_m"] = float(np.mean([e["path_m"] for e in ok])) if ok else None
    return out


def policy_env_config(policy: str, settings: list[str]) -> EnvConfig | None:
    """The env ``policy`` is evaluated in: its run config (a model ``.zip``) or the defaults,
    with ``settings`` such as ``"pedestrians.orca_fraction=0"`` applied (values in YAML).
    None when there is nothing to change (``evaluate`` then finds the run config itself)."""
    if not settings:
        return None
    base = run_env_config(Path(policy)) if policy.endswith(".zip") else None
    return apply_settings(base or EnvConfig(), settings)


def apply_settings(config: EnvConfig, settings: Iterable[str]) -> EnvConfig:
    """``config`` with dotted ``KEY=VALUE`` settings (values in YAML) applied, checked as
    strictly as a config file: ``["pedestrians.count=2", "robot.v_max=0.5"]``."""
    data = config.to_dict()
    for item in settings:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"env setting {item!r} is not KEY=VALUE, e.g. pedestrians.count=2")
        node = data
        *parents, leaf = key.split(".")
        for part in parents:
            if not isinstance(node.get(part), dict):
                raise ConfigError(f"env setting {key!r}: {part!r} is not a section of the env")
            node = node[part]
        node[leaf] = yaml.safe_load(raw)
    return EnvConfig.load(data)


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
    runs = [run_episode(env, act, seed + k) for k in range(episodes)]
    env.close()
    return {"policy": policy, "seed": seed, **summarise(runs), "runs": runs}
