"""One policy on seeded random ``lim2n/Nav-v0`` episodes: ``evaluate.py --policy``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym

import lim2n  # noqa: F401  (registers the envs)
from lim2n.config import ConfigError, apply_settings
from lim2n.envs.config import EnvConfig
from lim2n.metrics import run_episode, summarise
from lim2n.policies.registry import PolicyRef


def policy_env_config(policy: str, settings: Sequence[str]) -> EnvConfig | None:
    """The env ``policy`` is evaluated in: its run config (a model ``.zip``) or the defaults,
    with ``settings`` such as ``"pedestrians.orca_fraction=0"`` applied (values in YAML).
    None when there is nothing to change (:func:`evaluate` then finds the run config)."""
    if not settings:
        return None
    return apply_settings(PolicyRef(policy).env_config() or EnvConfig(), settings)


def evaluate(
    policy: str,
    config: EnvConfig | dict[str, Any] | str | None = None,
    episodes: int = 20,
    seed: int = 0,
) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes (seeds ``seed``, ``seed + 1``, ...) of ``policy`` (a
    registry name or a model ``.zip``) and summarise them; ``config`` defaults to the
    model's run config, else the env's defaults."""
    if episodes < 1:
        raise ConfigError(f"episodes must be >= 1, got {episodes}")
    if seed < 0:
        raise ConfigError(f"seed must be >= 0 (episode seeds are seed, seed + 1, ...), got {seed}")
    ref = PolicyRef(policy)
    env = gym.make(
        "lim2n/Nav-v0", config=EnvConfig.load(ref.env_config() if config is None else config)
    )
    env.action_space.seed(seed)
    act = ref.make(env)
    runs = [run_episode(env, act, seed + k) for k in range(episodes)]
    env.close()
    return {"policy": policy, "seed": seed, **summarise(runs), "runs": runs}


__all__ = ["evaluate", "policy_env_config"]
