"""Stable-Baselines3 at arm's length: imported on first use, one SAC loader, deterministic acts.

torch and stable-baselines3 come with the ``train`` extra; the env library and the classical
baselines work without them, so nothing here imports them at module load.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lim2n.metrics import Policy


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


def load_sac(path: str | Path, **kwargs: Any) -> Any:
    """The SB3 SAC model in ``path`` (a ``.zip``): the one place a model is loaded, for
    training (``env=...`` to go on learning) and for driving alike."""
    return import_sb3().SAC.load(Path(path), **kwargs)


def deterministic(model: Any) -> Policy:
    """The deterministic actions of a loaded SB3 model."""
    predict = model.predict

    def act(obs: Any) -> np.ndarray:
        action, _ = predict(obs, deterministic=True)
        return np.asarray(action)

    return act


__all__ = ["deterministic", "import_sb3", "load_sac"]
