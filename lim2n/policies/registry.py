"""The one policy registry: a name or a model file to the function that drives an env.

Every entry point that picks who drives — ``evaluate.py --policy``, the benchmark's methods,
the browser UI, ``lim2n demo`` and the hardware bridges — takes the same vocabulary:

* ``planner`` — A* on the inflated costmap with the told constraints, pure pursuit
  (:class:`~lim2n.policies.planner.PlannerWithCI`);
* ``gap`` — the reactive follow-the-gap controller
  (:class:`~lim2n.policies.reactive.GapFollower`);
* ``random`` — uniform random actions from the env's action space;
* a path to an SB3 SAC ``.zip`` — the trained policy, acting deterministically (SB3's or
  SBX's, ``sac.algo: sbx``: :func:`~lim2n.policies.sb3.load_sac` tells them apart). Inside the
  run folder that ``train.py`` wrote, :meth:`PolicyRef.env_config` gives the env it was
  trained in, so it is evaluated with the observation it learned from.

Example:
    >>> import gymnasium as gym, lim2n
    >>> from lim2n.policies.registry import load_policy
    >>> env = gym.make("lim2n/Nav-v0")
    >>> obs, _ = env.reset(seed=0)
    >>> act = load_policy("gap", env)
    >>> act(obs).shape
    (2,)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.config import ConfigError
from lim2n.envs.config import EnvConfig
from lim2n.errors import InputError
from lim2n.metrics import Policy
from lim2n.policies.sb3 import deterministic, load_sac, model_zip_data

NAMES = ("planner", "gap", "random")
"""The built-in policies; anything else must be an SB3 SAC model ``.zip``."""

_LABELS = {
    "planner": "classical planner with constraint info (A*)",
    "gap": "reactive gap follower",
    "random": "random actions",
}

# SAC models by (path, modification time): a benchmark worker loads each model once for
# all its episodes, and a model rewritten on disk is loaded afresh.
_MODELS: dict[tuple[str, int], Any] = {}


class PolicyError(InputError):
    """A policy name that is none of :data:`NAMES` and no SB3 SAC model ``.zip``."""


@dataclass(frozen=True)
class PolicyRef:
    """A policy by name (:data:`NAMES`) or SB3 SAC model path, checked when made."""

    name: str

    def __post_init__(self) -> None:
        if self.name in NAMES:
            return
        path = Path(self.name)
        if path.suffix != ".zip" or not path.is_file():
            raise PolicyError(
                f"policy {self.name!r}: use {', '.join(map(repr, NAMES))} or an existing "
                "SB3 SAC model .zip"
            )
        try:
            model_zip_data(path, "policy")
        except ConfigError as exc:
            raise PolicyError(
                f"{exc}; use {', '.join(map(repr, NAMES))} or a model train.py wrote"
            ) from None

    @property
    def is_model(self) -> bool:
        """A trained model (not a built-in controller)."""
        return self.name not in NAMES

    @property
    def label(self) -> str:
        """What a person is shown."""
        return _LABELS.get(self.name) or f"SAC policy {Path(self.name).name}"

    def env_config(self) -> EnvConfig | None:
        """The env a trained model needs (its run folder's config), else None."""
        if not self.is_model:
            return None
        from lim2n.policies.sac import run_env_config

        return run_env_config(self.name)

    def make(self, env: Any) -> Policy:
        """The policy driving ``env`` (a gym env, wrapped or not)."""
        if self.name == "planner":
            from lim2n.policies.planner import PlannerWithCI

            return PlannerWithCI(env)
        if self.name == "gap":
            from lim2n.policies.reactive import GapFollower

            return GapFollower.for_env(env)
        if self.name == "random":
            space = env.action_space
            return lambda obs: np.asarray(space.sample())
        return sb3_policy(self.name)


def load_policy(name_or_path: str | Path, env: Any) -> Policy:
    """The policy ``name_or_path`` (:data:`NAMES` or an SB3 SAC ``.zip``) driving ``env``."""
    return PolicyRef(str(name_or_path)).make(env)


def sb3_policy(model: str | Path, torch_threads: int | None = None) -> Policy:
    """Deterministic actions of the SB3 (or SBX) SAC ``.zip`` ``model``, loaded once (on the
    CPU; ``torch_threads`` sets torch's thread count first when given; an SBX model's JAX
    computes in one thread, :func:`~lim2n.policies.sb3.hold_jax_to_one_thread`)."""
    if torch_threads is not None:
        import torch

        torch.set_num_threads(torch_threads)
    path = Path(model).resolve()
    key = (str(path), path.stat().st_mtime_ns)
    if key not in _MODELS:
        _MODELS[key] = load_sac(path, device="cpu")
    return deterministic(_MODELS[key])


__all__ = ["NAMES", "PolicyError", "PolicyRef", "load_policy", "sb3_policy"]
