"""Stable-Baselines3 at arm's length: imported on first use, one SAC loader, deterministic acts.

torch and stable-baselines3 come with the ``train`` extra; the env library and the classical
baselines work without them, so nothing here imports them at module load.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.config import ConfigError
from lim2n.metrics import Policy

# What SB3's save writes into every model zip: the JSON of its settings and the weights.
_MODEL_MEMBERS = ("data", "policy.pth")
_MAX_DATA_BYTES = 16 * 1024 * 1024


def import_sb3() -> Any:
    """The ``stable_baselines3`` module, or an ImportError that says what to install."""
    try:
        import stable_baselines3
        import torch  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "training needs torch and stable-baselines3: pip install 'lim2n[train]' "
            "(on a CPU machine install torch==2.13.0 first, see the README)"
        ) from exc
    return stable_baselines3


def model_zip_data(path: str | Path, what: str = "model") -> dict[str, Any]:
    """The settings SB3 saved in the model zip ``path`` (its ``data`` JSON: ``num_timesteps``,
    ``n_envs``, ...), read without torch; a :class:`~lim2n.config.ConfigError` naming
    ``what`` and the file when it is missing or not an SB3 model zip."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{what} {p}: no such file; give an SB3 model .zip")
    try:
        with zipfile.ZipFile(p) as archive:
            names = set(archive.namelist())
            missing = [m for m in _MODEL_MEMBERS if m not in names]
            if missing:
                raise ConfigError(
                    f"{what} {p}: not an SB3 model .zip (no {', '.join(missing)} inside)"
                )
            if archive.getinfo("data").file_size > _MAX_DATA_BYTES:
                raise ConfigError(f"{what} {p}: its data entry is too large for an SB3 model")
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ConfigError(f"{what} {p}: not an SB3 model .zip ({exc})") from None
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        raise ConfigError(f"{what} {p}: its data entry is not SB3's JSON") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{what} {p}: its data entry is not SB3's JSON object")
    return data


def load_sac(path: str | Path, **kwargs: Any) -> Any:
    """The SB3 SAC model in ``path`` (a ``.zip``): the one place a model is loaded, for
    training (``env=...`` to go on learning) and for driving alike."""
    return import_sb3().SAC.load(Path(path), **kwargs)


def deterministic(model: Any) -> Policy:
    """The deterministic actions of a loaded SB3 model: what ``model.predict(obs,
    deterministic=True)`` returns, without its per-call switch of every layer to eval mode
    (a third of the time of a step of the benchmark). The policy is put in eval mode once;
    a model that trains again switches it back itself."""
    import torch
    from gymnasium import spaces

    policy = model.policy
    space = policy.action_space
    if not isinstance(space, spaces.Box) or not policy.squash_output:
        predict = model.predict
        return lambda obs: np.asarray(predict(obs, deterministic=True)[0])
    policy.set_training_mode(False)

    def act(obs: Any) -> np.ndarray:
        if policy.training:  # trained again since: back to eval mode
            policy.set_training_mode(False)
        with torch.no_grad():
            tensor, vectorized = policy.obs_to_tensor(obs)
            out = policy._predict(tensor, deterministic=True)
        action = policy.unscale_action(out.cpu().numpy().reshape((-1, *space.shape)))
        return np.asarray(action if vectorized else action.squeeze(axis=0))

    return act


__all__ = ["deterministic", "import_sb3", "load_sac", "model_zip_data"]
