"""Stable-Baselines3 at arm's length: imported on first use, one SAC loader, deterministic acts.

torch and stable-baselines3 come with the ``train`` extra, SBX (``sbx-rl``: SB3's SAC in
JAX, same API) with the ``sbx`` extra; the env library and the classical baselines work
without them, so nothing here imports them at module load. :func:`load_sac` loads a model
of either kind, told apart by what the zip says (:func:`model_kind`).
"""

from __future__ import annotations

import base64
import contextlib
import importlib
import json
import os
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.config import ConfigError
from lim2n.metrics import Policy

# What SB3's save writes into every model zip: the JSON of its settings and the weights.
# SBX pickles its flax weights into the data JSON (its policy entry); it has no policy.pth.
_MODEL_MEMBERS = ("data", "policy.pth")
_MAX_DATA_BYTES = 16 * 1024 * 1024

KINDS = ("sb3", "sbx")
"""The kinds of SAC model: SB3's (torch) and SBX's (JAX); ``sac.algo`` names one."""

# Eigen's dot and convolution kernels in one thread; XLA reads XLA_FLAGS once, when JAX starts.
_XLA_ONE_THREAD = ("--xla_cpu_multi_thread_eigen=false",)
_ONE_THREAD_VARS = ("TF_NUM_INTRAOP_THREADS", "TF_NUM_INTEROP_THREADS", "OMP_NUM_THREADS")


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


def hold_jax_to_one_thread() -> bool:
    """Start JAX's CPU backend computing in one thread, as torch is held with
    ``torch_threads: 1``, so that two runs share two cores.

    XLA's CPU client sizes its pool of compute threads by the cores the process may run on
    when the backend starts, whatever ``XLA_FLAGS`` says (``--xla_cpu_multi_thread_eigen=false``
    holds only Eigen's kernels), so the backend is started while this thread may run on one
    core; then every thread of the process may run on all its cores again. ``XLA_FLAGS``
    gets the Eigen flag and the TF/OMP thread counts are set to 1, where unset; flags
    already in ``XLA_FLAGS`` stay as they are. Call it before anything starts JAX: False
    when JAX was imported before (its backend may have started with all cores)."""
    fresh = "jax" not in sys.modules
    flags = os.environ.get("XLA_FLAGS", "").split()
    names = {f.split("=")[0] for f in flags}
    flags += [f for f in _XLA_ONE_THREAD if f.split("=")[0] not in names]
    os.environ["XLA_FLAGS"] = " ".join(flags)
    for var in _ONE_THREAD_VARS:
        os.environ.setdefault(var, "1")
    jax = importlib.import_module("jax")
    tasks = Path("/proc/self/task")
    if not (hasattr(os, "sched_setaffinity") and tasks.is_dir()):
        jax.devices("cpu")  # no affinity to set (not Linux): the flags alone
        return fresh
    cores = os.sched_getaffinity(0)
    before: dict[int, set[int]] = {}
    for task in tasks.iterdir():
        with contextlib.suppress(OSError, ValueError):  # a thread that ended meanwhile
            before[int(task.name)] = os.sched_getaffinity(int(task.name))
    os.sched_setaffinity(0, {min(cores)})
    try:
        jax.devices("cpu")  # starts the backend (a no-op once started)
    finally:
        # Its new threads took this thread's one core; give them, and this one, all back.
        for task in tasks.iterdir():
            with contextlib.suppress(OSError, ValueError):
                os.sched_setaffinity(int(task.name), before.get(int(task.name), cores))
    return fresh


def import_sbx() -> Any:
    """The ``sbx`` module (JAX held to one CPU thread first, :func:`hold_jax_to_one_thread`),
    or an ImportError that says what to install."""
    import_sb3()
    try:
        hold_jax_to_one_thread()
        return importlib.import_module("sbx")
    except ImportError as exc:
        raise ImportError(
            "SBX models and sac.algo: sbx need sbx-rl (SB3's SAC in JAX): pip install 'lim2n[sbx]'"
        ) from exc


def model_zip_data(path: str | Path, what: str = "model") -> dict[str, Any]:
    """The settings SB3 saved in the model zip ``path`` (its ``data`` JSON: ``num_timesteps``,
    ``n_envs``, ...), read without torch; a :class:`~lim2n.config.ConfigError` naming
    ``what`` and the file when it is missing or not an SB3 (or SBX) model zip."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{what} {p}: no such file; give an SB3 model .zip")
    try:
        with zipfile.ZipFile(p) as archive:
            names = set(archive.namelist())
            if "data" not in names:
                missing = [m for m in _MODEL_MEMBERS if m not in names]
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
    # SB3 keeps the weights in policy.pth; SBX pickles them into the data (its "policy").
    if "policy.pth" not in names and not (_kind_of(data) == "sbx" and "policy" in data):
        raise ConfigError(f"{what} {p}: not an SB3 model .zip (no policy.pth inside)")
    return data


def _kind_of(data: dict[str, Any]) -> str:
    """``sbx`` when the saved policy class is SBX's, else ``sb3``."""
    policy_class = data.get("policy_class")
    if not isinstance(policy_class, dict):
        return "sb3"
    module = policy_class.get("__module__")
    if isinstance(module, str):
        return "sbx" if module.split(".")[0] == "sbx" else "sb3"
    # No module text: the class's pickle names its module (``sbx.sac.policies``).
    try:
        pickled = base64.b64decode(str(policy_class.get(":serialized:", "")), validate=False)
    except ValueError:
        return "sb3"
    return "sbx" if b"sbx." in pickled and b"stable_baselines3" not in pickled else "sb3"


def model_kind(model: str | Path | dict[str, Any], what: str = "model") -> str:
    """The kind of SAC model (:data:`KINDS`) the zip ``model`` (or its ``data``,
    :func:`model_zip_data`) holds: ``sbx`` for SBX's, ``sb3`` for SB3's."""
    return _kind_of(model if isinstance(model, dict) else model_zip_data(model, what))


def is_sbx(model: Any) -> bool:
    """Whether the loaded model is SBX's (JAX), not SB3's (torch)."""
    return type(model).__module__.split(".")[0] == "sbx"


def load_sac(path: str | Path, **kwargs: Any) -> Any:
    """The SAC model in ``path`` (a ``.zip``), SB3's or SBX's as the zip says
    (:func:`model_kind`): the one place a model is loaded, for training (``env=...`` to go
    on learning) and for driving alike. An SBX model without ``sbx-rl`` installed is an
    ImportError that says what to install."""
    path = Path(path)
    module = import_sbx() if model_kind(path) == "sbx" else import_sb3()
    return module.SAC.load(path, **kwargs)


def deterministic(model: Any) -> Policy:
    """The deterministic actions of a loaded SB3 or SBX model: what ``model.predict(obs,
    deterministic=True)`` returns. For SB3 it skips predict's per-call switch of every layer
    to eval mode (a third of the time of a step of the benchmark): the policy is put in eval
    mode once; a model that trains again switches it back itself. An SBX policy (flax) has
    no modes, and acts through its own predict."""
    if is_sbx(model):
        predict_sbx = model.predict
        return lambda obs: np.asarray(predict_sbx(obs, deterministic=True)[0])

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


__all__ = [
    "KINDS",
    "deterministic",
    "hold_jax_to_one_thread",
    "import_sb3",
    "import_sbx",
    "is_sbx",
    "load_sac",
    "model_kind",
    "model_zip_data",
]
