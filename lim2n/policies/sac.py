"""Stable-Baselines3 SAC on lim2n/Nav-v0: typed training config, run folders, resumable runs.

torch and stable-baselines3 are imported only when training or loading starts, so the env
library works without them (``pip install 'lim2n[train]'``). ``sac.algo: sbx`` trains SBX's
SAC (JAX, the same algorithm and API; ``pip install 'lim2n[sbx]'``) instead.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import FrameType
from typing import IO, Any, Literal

import yaml

from lim2n.config import (
    ConfigError,
    deep_update,
    load_config,
    load_json,
    num,
    to_dict,
    validate,
    with_overrides,
)
from lim2n.envs.config import EnvConfig
from lim2n.policies.sb3 import KINDS, import_sb3, import_sbx, load_sac, model_kind, model_zip_data

MAX_SEED = 2**31 - 1
"""The largest seed: the run seeds its envs, demonstrations and evaluations from it
(``seed + 1_000_000 + i``), and numpy's global seed must stay below 2**32."""
MAX_STEPS = 10**12
"""The most env steps a count in the config may name: far beyond any run, and small enough
that SB3's progress fractions stay exact."""
_MAX_INT = 2**53


def _refuse_huge_ints(obj: Any, where: str) -> None:
    """Refuse integers too large to be a float (the range checks compare floats) before
    anything compares them, naming the dotted key."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        items = value if isinstance(value, tuple) else (value,)
        for item in items:
            if isinstance(item, int) and not isinstance(item, bool) and abs(item) > _MAX_INT:
                key = f"{where}.{f.name}" if where else f.name
                raise ConfigError(
                    f"{key}: a {item.bit_length()}-bit integer is too large; it must be below 2**53"
                )


def _is_ent_coef(value: str) -> bool:
    """SB3's ``ent_coef``: ``auto``, ``auto_X`` or ``X``, X a finite number > 0."""
    if value == "auto":
        return True
    try:
        x = float(value.removeprefix("auto_"))
    except ValueError:
        return False
    return 0 < x < float("inf")


@dataclass(frozen=True)
class SACConfig:
    """SAC hyper-parameters (SB3 names and meanings)."""

    learning_rate: float = num(3e-4, gt=0, le=1)
    buffer_size: int = num(300_000, ge=1, le=100_000_000, unit="transitions")
    batch_size: int = num(256, ge=1, le=1_000_000, unit="transitions")
    gamma: float = num(0.99, ge=0, le=1)
    tau: float = num(0.005, gt=0, le=1)
    train_freq: int = num(1, ge=1, le=1_000_000, unit="env steps")
    """Env steps (per env) between updates."""
    gradient_steps: int = num(1, ge=-1, le=1_000_000)
    """Gradient steps per update; -1: as many as env steps since the last."""
    learning_starts: int = num(2_000, ge=0, le=MAX_STEPS, unit="env steps")
    ent_coef: str = "auto"
    """``auto`` (learned), ``auto_X`` (learned from X) or a fixed positive number."""
    net_arch: tuple[int, ...] = num((256, 256), ge=1, le=16_384, unit="units")
    extractor: str = "mlp"
    """Features of the Dict observation: ``mlp`` (SB3's concatenation, then the MLP) or
    ``cnn1d`` (a circular 1D CNN over the scan first; see lim2n.policies.extractors)."""
    algo: str = "sb3"
    """Whose SAC trains: ``sb3`` (Stable-Baselines3, torch) or ``sbx`` (SBX, the same
    algorithm and API in JAX, held to one CPU thread; ``pip install 'lim2n[sbx]'``). SBX
    flattens a Dict observation into one MLP input, as ``mlp`` does, and has no ``cnn1d``.
    A saved model is bound to its kind: resume and init_from need the same ``algo``."""
    store_action: Literal["policy", "executed"] = "policy"
    """What the replay buffer keeps of a step the people monitor changed (``env.shield``):
    ``policy`` (the policy's action, as SAC does: the monitor is part of the world the policy
    acts in, and ``reward.monitor`` teaches it to need the monitor less) or ``executed`` (the
    action the base got, ``info["executed_action"]``: the critic learns what the base did,
    as from a demonstration). ``executed`` cannot go with a ``reward.monitor`` penalty: the
    penalty, paid for the policy's unsafe action, would land on the safe one the monitor
    chose. Not bound to the model: a resume may change it."""

    def __post_init__(self) -> None:
        _refuse_huge_ints(self, "sac")
        if self.extractor not in ("mlp", "cnn1d"):
            raise ConfigError(f"sac.extractor must be 'mlp' or 'cnn1d', got {self.extractor!r}")
        if self.algo not in KINDS:
            raise ConfigError(
                f"sac.algo must be {' or '.join(map(repr, KINDS))}, got {self.algo!r}"
            )
        if self.algo == "sbx" and self.extractor != "mlp":
            raise ConfigError(
                f"sac.extractor: {self.extractor} is a torch extractor, which SBX (sac.algo: "
                "sbx) cannot use; use extractor: mlp with sbx, or algo: sb3"
            )
        if self.store_action not in ("executed", "policy"):
            raise ConfigError(
                f"sac.store_action must be 'executed' or 'policy', got {self.store_action!r}"
            )
        if not _is_ent_coef(self.ent_coef):
            raise ConfigError(
                f"sac.ent_coef must be 'auto', 'auto_X' or a number X, with X > 0, "
                f"got {self.ent_coef!r}"
            )
        validate(self, "sac")


@dataclass(frozen=True)
class CurriculumStage:
    """Env changes that hold while a run is short of ``until`` env steps."""

    until: int
    env: dict[str, Any] = field(default_factory=dict)
    """Keys of the env section (nested, as there) that differ in this stage, e.g.
    ``{pedestrians: {count: 1}, world: {num_squares: 1}}``."""


@dataclass(frozen=True)
class TrainConfig:
    """One training run: env, length, parallelism, output and SAC settings."""

    env: EnvConfig = field(default_factory=EnvConfig)
    total_steps: int = num(200_000, ge=1, le=MAX_STEPS, unit="env steps")
    """Env steps summed over all envs."""
    n_envs: int = num(2, ge=1, le=256, unit="envs")
    """Parallel envs."""
    vec_env: str = "subproc"
    """``subproc`` (one process per env) or ``dummy`` (all envs in the training process:
    one core in all, which leaves the other core to a second run)."""
    seed: int = num(0, ge=0, le=MAX_SEED)
    torch_threads: int = num(1, ge=1, le=1024, unit="threads")
    """torch intra-op threads; 1 lets two runs share two cores well."""
    checkpoint_every: int = num(25_000, ge=1, le=MAX_STEPS, unit="env steps")
    """Env steps between checkpoints."""
    keep_replay_buffers: int = num(0, ge=0, le=1_000_000, unit="checkpoints")
    """Keep the replay buffers of only this many newest checkpoints (0: all). A resume needs
    the newest; each is as large as the buffer (about 1 kB a transition)."""
    eval_every: int = num(25_000, ge=0, le=MAX_STEPS, unit="env steps")
    """Env steps between evaluations on held-back seeds (0: none)."""
    eval_episodes: int = num(20, ge=1, le=1_000_000, unit="episodes")
    eval_seed: int = num(100_000, ge=0, le=MAX_SEED)
    """First seed of the held-back evaluation episodes (training uses other seeds)."""
    eval_env: dict[str, Any] = field(default_factory=dict)
    """Changes to the env section (nested, as there) for the held-back evaluation only, e.g.
    ``{world: {generated_share: 1.0, generated_seeds: [1000000, 1001000]}}``: generated
    homes from a seed range training never draws from."""
    demo_steps: int = num(0, ge=0, le=MAX_STEPS, unit="env steps")
    """Env steps of the constraint-aware planner (:class:`~lim2n.policies.planner.PlannerWithCI`)
    on training episodes, stored in the replay buffer before SAC starts: demonstrations that
    show the critic what reaching a goal looks like. Not counted in ``total_steps``."""
    curriculum: tuple[CurriculumStage, ...] = ()
    """Easier episodes first: each stage's env changes hold until its ``until`` (env steps,
    increasing); after the last, the env section as written. Only what episodes draw, the
    task, the reward and the episode length may change (see ``NavEnv.reconfigure``).
    Demonstrations and the held-out evaluation use the env section as written."""
    init_from: str = ""
    """A model ``.zip`` to start from (fine-tuning): its weights, its SAC settings (the
    ``sac`` section is then unused, but for ``sac.algo``, which must be the model's kind)
    and the replay buffer saved beside it, if any. The run gets its own folder and counts
    its own steps."""
    out_dir: str = "runs"
    run_name: str = ""
    """Run folder name under out_dir; empty: ``sac-<seed>-<timestamp>``."""
    sac: SACConfig = field(default_factory=SACConfig)

    def __post_init__(self) -> None:
        _refuse_huge_ints(self, "")
        validate(self)
        if self.sac.extractor == "cnn1d" and (
            self.env.observation.flatten or "scan" not in self.env.observation.types
        ):
            raise ConfigError(
                "sac.extractor: cnn1d needs a Dict observation with a scan; set "
                "env.observation.flatten: false and include the scan type, or use mlp"
            )
        if self.sac.store_action == "executed":
            paid = [
                where
                for where, env in self._envs()
                if env.shield.enabled and env.reward.monitor != 0.0
            ]
            if paid:
                raise ConfigError(
                    f"sac.store_action: executed with reward.monitor in {', '.join(paid)}: the "
                    "penalty for the policy's unsafe action would land on the safe action the "
                    "monitor chose; use store_action: policy with the penalty, or set "
                    "reward.monitor: 0"
                )
        backing = [w for w, env in self._envs() if env.shield.enabled and env.shield.reverse > 0]
        if backing:
            raise ConfigError(
                f"shield.reverse in {', '.join(backing)}: a step back is not an action the "
                "policy has, so the replay buffer cannot hold what the base did; train with "
                "shield.reverse: 0 and switch it on where the policy runs"
            )
        if self.vec_env not in ("subproc", "dummy"):
            raise ConfigError(f"vec_env must be 'subproc' or 'dummy', got {self.vec_env!r}")
        last = 0
        for i, stage in enumerate(self.curriculum):
            if stage.until <= last:
                raise ConfigError(
                    f"curriculum[{i}].until must be > {last} (stages in order), got {stage.until}"
                )
            last = stage.until
            changed = self.env.fixed_changes(self.stage_env(i))
            if changed:
                raise ConfigError(
                    f"curriculum[{i}].env changes {', '.join(changed)}; a stage may change only "
                    "what episodes draw, the task, the reward and max_steps"
                )
        if self.eval_env:
            changed = self.env.fixed_changes(self.evaluation_env())
            if changed:
                raise ConfigError(
                    f"eval_env changes {', '.join(changed)}; the evaluation may change only "
                    "what episodes draw, the task, the reward and max_steps"
                )

    def _envs(self) -> list[tuple[str, EnvConfig]]:
        """Every env training plays, by where it is written: the curriculum's stages and the
        env section."""
        stages = [(f"curriculum[{i}].env", self.stage_env(i)) for i in range(len(self.curriculum))]
        return [*stages, ("env", self.env)]

    def monitored(self) -> bool:
        """Whether any env training plays runs the people monitor."""
        return any(env.shield.enabled for _, env in self._envs())

    def evaluation_env(self) -> EnvConfig:
        """The env of the held-back evaluation: the env section with ``eval_env``."""
        try:
            return EnvConfig.load(deep_update(self.env.to_dict(), self.eval_env))
        except (ConfigError, ValueError) as exc:
            raise ConfigError(f"eval_env: {exc}") from exc

    def env_at(self, steps: int) -> EnvConfig:
        """The env training plays at ``steps`` env steps: its curriculum stage's, else the
        env section as written."""
        for i, stage in enumerate(self.curriculum):
            if steps < stage.until:
                return self.stage_env(i)
        return self.env

    def stage_env(self, index: int) -> EnvConfig:
        """The env of curriculum stage ``index`` (the env section with its changes)."""
        try:
            return EnvConfig.load(deep_update(self.env.to_dict(), self.curriculum[index].env))
        except (ConfigError, ValueError) as exc:
            raise ConfigError(f"curriculum[{index}].env: {exc}") from exc

    @classmethod
    def load(cls, path: str | Path, overrides: dict[str, Any] | None = None) -> TrainConfig:
        """Load a YAML config, then apply top-level ``overrides`` (e.g. from the CLI)."""
        return with_overrides(load_config(cls, path), overrides)


_KIND_NAMES = {"sb3": "Stable-Baselines3's SAC, torch", "sbx": "SBX's SAC, JAX"}


def _policy_kwargs(s: SACConfig) -> dict[str, Any]:
    kwargs: dict[str, Any] = {"net_arch": list(s.net_arch)}
    if s.extractor != "mlp":  # never with sbx (SACConfig refuses it)
        from lim2n.policies.extractors import EXTRACTORS

        kwargs["features_extractor_class"] = EXTRACTORS[s.extractor]
    return kwargs


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True, timeout=5
        )
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def run_config_path(model: str | Path) -> Path | None:
    """The ``config.yaml`` of the run folder a model lies in (beside the model, or one folder
    up for a checkpoint); None outside a run folder."""
    path = Path(model)
    for folder in (path.parent, path.parent.parent):
        if (folder / "config.yaml").is_file():
            return folder / "config.yaml"
    return None


def run_env_config(model: str | Path) -> EnvConfig | None:
    """The env config a model was trained with (:func:`run_config_path`); None outside a
    run folder."""
    path = run_config_path(model)
    return None if path is None else TrainConfig.load(path).env


def _worker_env(**kwargs: Any) -> Any:
    """One training env in a SubprocVecEnv worker, made as SB3 makes ``"lim2n:lim2n/Nav-v0"``.

    A Ctrl-C reaches the whole process group; the worker ignores it (and SIGTERM), so that
    the training process, which handles both, can finish its step, save the run and close
    its workers itself."""
    import gymnasium as gym

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        return gym.make("lim2n:lim2n/Nav-v0", render_mode="rgb_array", **kwargs)
    except TypeError:
        return gym.make("lim2n:lim2n/Nav-v0", **kwargs)


def make_vec_env(cfg: TrainConfig, seed: int | None = None, in_process: bool = False) -> Any:
    """The vectorised training envs (Monitor-wrapped for episode statistics), seeded with
    ``seed`` (default ``cfg.seed``); ``in_process`` forces a DummyVecEnv, whose ``envs`` the
    caller can reach (the planner demonstrations need them)."""
    import_sb3()
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    subproc = cfg.n_envs > 1 and cfg.vec_env == "subproc" and not in_process
    return sb3_make_vec_env(
        _worker_env if subproc else "lim2n:lim2n/Nav-v0",
        n_envs=cfg.n_envs,
        seed=cfg.seed if seed is None else seed,
        env_kwargs={"config": cfg.env.to_dict()},
        monitor_kwargs={"info_keywords": ("is_success", "collision")},
        vec_env_cls=SubprocVecEnv if subproc else DummyVecEnv,
    )


def collect_demonstrations(
    model: Any, cfg: TrainConfig, steps: int, stop: Callable[[], bool] = lambda: False
) -> dict[str, float]:
    """Drive training episodes (seeds apart from the run's) with the planner and add the
    transitions to ``model``'s replay buffer, until ``steps`` or ``stop()``. Returns the
    demonstrations' outcome counts (``demo_steps``: the steps driven)."""
    import numpy as np

    from lim2n.policies.callbacks import executed_actions
    from lim2n.policies.planner import PlannerWithCI

    env = make_vec_env(cfg, seed=cfg.seed + 1_000_000, in_process=True)
    planners = [PlannerWithCI(e) for e in env.envs]
    obs = env.reset()
    episodes = successes = 0
    rows = max(1, steps // cfg.n_envs)
    for row in range(rows):
        if stop():
            rows = row
            break
        actions = np.stack([p(None) for p in planners])
        step: Any = env.step(actions)
        new_obs, rewards, dones, infos = step
        if cfg.sac.store_action == "executed":  # as StoreExecutedActions does for SAC's own
            actions = executed_actions(actions, infos)
        # A finished env's new_obs is already the next episode's first: store the true end.
        next_obs = (
            {k: v.copy() for k, v in new_obs.items()}
            if isinstance(new_obs, dict)
            else new_obs.copy()
        )
        for i in np.flatnonzero(dones):
            end = infos[i]["terminal_observation"]
            if isinstance(next_obs, dict):
                for k in next_obs:
                    next_obs[k][i] = end[k]
            else:
                next_obs[i] = end
            episodes += 1
            successes += bool(infos[i].get("is_success"))
        model.replay_buffer.add(obs, next_obs, actions, rewards, dones, infos)
        obs = new_obs
    env.close()
    return {
        "demo_steps": float(steps if rows == max(1, steps // cfg.n_envs) else rows * cfg.n_envs),
        "demo_episodes": float(episodes),
        "demo_success_rate": successes / max(1, episodes),
    }


def replay_buffer_of(checkpoint: Path) -> Path:
    """Where SB3's CheckpointCallback saved the replay buffer of ``checkpoint``
    (``model_N_steps.zip`` -> ``model_replay_buffer_N_steps.pkl``)."""
    prefix, sep, rest = checkpoint.stem.rpartition("_")
    prefix, sep, steps = prefix.rpartition("_")
    if sep and rest == "steps" and steps.isdigit():
        return checkpoint.with_name(f"{prefix}_replay_buffer_{steps}_steps.pkl")
    return checkpoint.with_suffix(".replay_buffer.pkl")  # not a checkpoint: none saved


def run_folder(checkpoint: str | Path, what: str = "resume") -> Path:
    """The run folder a checkpoint (``RUN/checkpoints/model_N_steps.zip``) or model
    (``RUN/model.zip``) belongs to; a :class:`ConfigError` naming ``what`` when it holds no
    ``config.yaml`` (the run it continues would be unknown)."""
    path = Path(checkpoint)
    run_dir = path.parent.parent if path.parent.name == "checkpoints" else path.parent
    if not (run_dir / "config.yaml").is_file():
        raise ConfigError(
            f"{what} {path}: {run_dir} is not a run folder (no config.yaml); resume a "
            "checkpoint inside the run folder train.py wrote, or start a new run from it "
            "with init_from"
        )
    return run_dir


def read_meta(run_dir: str | Path) -> dict[str, Any]:
    """The run's ``meta.json`` as a dict; empty when there is none (yet)."""
    path = Path(run_dir) / "meta.json"
    if not path.is_file():
        return {}
    meta = load_json(path, "run meta.json")
    if not isinstance(meta, dict):
        raise ConfigError(f"{path}: expected a JSON object, got {type(meta).__name__}")
    return meta


def _diff(a: Any, b: Any, prefix: str = "") -> dict[str, tuple[Any, Any]]:
    """The dotted keys where the plain config data ``a`` and ``b`` differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        out: dict[str, tuple[Any, Any]] = {}
        for key in sorted({*a, *b}, key=str):
            out.update(_diff(a.get(key), b.get(key), f"{prefix}{key}."))
        return out
    return {} if a == b else {prefix.rstrip("."): (a, b)}


# Set again by every resume (the run folder a checkpoint lies in), never a change.
_WHERE_FIELDS = ("out_dir", "run_name")
# Read from the config by every segment, not restored from the checkpoint by SB3.
_UNBOUND_SAC = ("sac.store_action",)


def resume_changes(
    run: TrainConfig, cfg: TrainConfig, checkpoint: str | Path, data: dict[str, Any]
) -> dict[str, tuple[Any, Any]]:
    """The settings ``cfg`` changes from the config ``run`` of the run that ``checkpoint``
    (whose SB3 ``data``, :func:`~lim2n.policies.sb3.model_zip_data`) continues, by dotted key.

    Refused with a :class:`ConfigError` naming them: what the saved model is bound to (the
    env's policy fields and fixed world, :meth:`EnvConfig.fixed_changes`; the ``sac``
    section, which SB3 restores from the checkpoint whatever the config says, but for
    ``store_action``), how the run
    began (``init_from``, ``demo_steps``), and ``n_envs`` when the checkpoint's replay buffer,
    filled one row per vector step, comes with it. The rest (``total_steps`` to extend the
    run, ``seed`` for fresh episodes, the episodes the env draws, the reward, evaluation and
    checkpoint intervals) may change; the resume record in ``meta.json`` keeps them."""
    changes = {
        k: v
        for k, v in _diff(to_dict(run), to_dict(cfg)).items()
        if k.split(".")[0] not in _WHERE_FIELDS
    }
    bound = [f"env.{k}" for k in run.env.fixed_changes(cfg.env)]
    bound += [
        k
        for k in changes
        if (k.startswith("sac.") and k not in _UNBOUND_SAC) or k in ("init_from", "demo_steps")
    ]
    saved_envs = data.get("n_envs")
    if (
        cfg.n_envs != saved_envs
        and isinstance(saved_envs, int)
        and replay_buffer_of(Path(checkpoint)).is_file()
    ):
        bound.append(f"n_envs (its replay buffer holds rows of {saved_envs})")
    if bound:
        shown = []
        for key in bound:
            old, new = changes.get(key, (None, None))
            values = f" {old!r} -> {new!r}" if key in changes and len(repr((old, new))) < 60 else ""
            shown.append(key + values)
        raise ConfigError(
            f"resume {checkpoint}: the config changes {', '.join(shown)}, which the saved "
            "model is bound to; resume with the run's own config (train.py without --config), "
            "or start a new run from the checkpoint with init_from"
        )
    return changes


class StopSignals:
    """While a run trains, SIGINT (Ctrl-C) and SIGTERM ask it to stop and save instead of
    ending the process: the first sets :attr:`received`, which :meth:`requested` reports to
    the SB3 callback that ends ``learn``; later ones, while the run saves, only say so. The
    previous handlers come back on exit. Outside the main thread (where Python cannot set
    handlers) it sets none and :meth:`requested` stays False."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.received: str | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            # None: a handler set outside Python, which cannot be put back; the default is.
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        self._previous.clear()

    def requested(self) -> bool:
        """Whether a signal asked the run to stop."""
        return self.received is not None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        if self.received is None:
            self.received = name
            note = f"\n{name}: stopping after this step to save the run\n"
        else:
            note = f"\n{name}: still saving the run; it stops when the files are written\n"
        # os.write, not print: the handler may run while the progress bar is mid-write.
        os.write(2, note.encode())


@contextmanager
def _replacing(path: Path) -> Iterator[IO[bytes]]:
    """A file to write ``path`` through: a temporary beside it, renamed onto ``path`` only
    when complete, so that an interruption never leaves a half-written file under its name."""
    tmp = path.with_name(f".{path.name}.partial")
    try:
        with tmp.open("wb") as fh:
            yield fh
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    with _replacing(path) as fh:
        fh.write((json.dumps(data, indent=2) + "\n").encode())


def _save_checkpoint(model: Any, run_dir: Path) -> Path:
    """Save ``model`` and its replay buffer as CheckpointCallback does
    (``checkpoints/model_N_steps.zip`` and ``model_replay_buffer_N_steps.pkl``)."""
    checkpoint = run_dir / "checkpoints" / f"model_{int(model.num_timesteps)}_steps.zip"
    checkpoint.parent.mkdir(parents=True, exist_ok=True)
    with _replacing(replay_buffer_of(checkpoint)) as fh:
        model.save_replay_buffer(fh)
    with _replacing(checkpoint) as fh:
        model.save(fh)
    return checkpoint


def train(
    cfg: TrainConfig,
    resume: str | Path | None = None,
    progress_bar: bool = True,
    callbacks: Sequence[Any] = (),
) -> Path:
    """Train SAC; write the run folder and return its path.

    The run folder holds ``config.yaml`` (resolved), ``command.txt``, ``meta.json`` (git
    commit, seed, wall time), ``checkpoints/``, TensorBoard logs in ``tb/`` and
    ``model.zip``. ``resume`` continues from a checkpoint or model zip inside a run folder,
    with ``cfg`` checked against the run's ``config.yaml`` (:func:`resume_changes`), which
    stays as it is; ``meta.json`` gets a record of each resume in ``resumes``.
    ``callbacks`` (SB3 callbacks) run after the run's own.

    SIGINT or SIGTERM during training stops it after the current step and saves the run
    (``model.zip``, a checkpoint with its replay buffer, ``meta.json`` with ``stopped_by``
    and ``resume_from``, the checkpoint to resume); then it returns as a finished run does.
    """
    # Every check comes before anything is imported, written or built.
    resume = Path(resume) if resume is not None else None
    start = resume or (Path(cfg.init_from) if cfg.init_from else None)
    if start is not None and not start.is_file():
        if resume is not None:
            raise ConfigError(f"--resume {resume}: no such checkpoint file")
        raise ConfigError(f"init_from {start}: no such model file; train it first")
    what = "resume" if resume else "init_from"
    data = model_zip_data(start, what) if start else {}
    if start is not None and model_kind(data) != cfg.sac.algo:
        kind = model_kind(data)
        raise ConfigError(
            f"{what} {start}: an {kind} model ({_KIND_NAMES[kind]}), but the config says "
            f"sac.algo: {cfg.sac.algo}; a model is bound to its kind: set sac.algo: {kind}, "
            "or start a new run without it"
        )
    changes: dict[str, tuple[Any, Any]] = {}
    previous: dict[str, Any] = {}
    if resume is not None:
        run_dir = run_folder(resume)
        run_cfg = TrainConfig.load(run_dir / "config.yaml")
        # The resolved config names the folder it continues, whatever the command line said.
        cfg = replace(cfg, out_dir=str(run_dir.parent), run_name=run_dir.name)
        changes = resume_changes(run_cfg, cfg, resume, data)
        previous = read_meta(run_dir)  # read now: a broken one must not cost the training
        done = int(data.get("num_timesteps", 0))
        if cfg.total_steps <= done:
            raise ConfigError(
                f"resume {resume}: the run is at {done} steps, so total_steps {cfg.total_steps} "
                f"is reached; give a larger total_steps (--total-steps) to go on"
            )
    else:
        name = cfg.run_name or f"sac-{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
        run_dir = Path(cfg.out_dir) / name
        if run_dir.exists() and any(run_dir.iterdir()):
            raise ConfigError(f"run folder {run_dir} exists; pick another run_name or --resume")
        saved_envs = data.get("n_envs")
        if (
            start is not None
            and isinstance(saved_envs, int)
            and saved_envs != cfg.n_envs
            and replay_buffer_of(start).is_file()
        ):
            raise ConfigError(
                f"init_from {start}: its replay buffer holds rows of {saved_envs} envs; set "
                f"n_envs: {saved_envs} (got {cfg.n_envs})"
            )
    algo = import_sbx() if cfg.sac.algo == "sbx" else import_sb3()
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from lim2n.policies.callbacks import (
        CheckpointTimes,
        Curriculum,
        EpisodeStatsCallback,
        PeriodicEval,
        PruneReplayBuffers,
        StopOnRequest,
        StoreExecutedActions,
        TrainClock,
        checkpoint_time,
        write_checkpoint_time,
    )

    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"run folder {run_dir}: cannot create it: {exc.strerror}") from exc
    torch.set_num_threads(cfg.torch_threads)
    if resume is None:
        (run_dir / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))
    with (run_dir / "command.txt").open("a") as fh:
        fh.write(" ".join(sys.argv) + "\n")
    with StopSignals() as stop:
        # The first episodes too are the curriculum's (the envs reset when they are built).
        at = int(data.get("num_timesteps", 0)) if resume is not None else 0
        env = make_vec_env(replace(cfg, env=cfg.env_at(at)))
        try:
            loaded: dict[str, Any] = {}
            if start is not None:
                model = load_sac(start, env=env, tensorboard_log=str(run_dir / "tb"))
                replay = replay_buffer_of(start)
                loaded = {"started_from": str(start), "replay_buffer": None}
                if replay.is_file():
                    model.load_replay_buffer(replay)
                    loaded["replay_buffer"] = str(replay)
                    if resume is None:
                        # A fine-tune counts its own steps; its buffer is full, so it learns
                        # at once rather than first acting at random for learning_starts.
                        model.learning_starts = 0
                elif resume is not None:
                    # Said, not refused: a run may be resumed from an older checkpoint on
                    # purpose, but learning from an empty buffer is rarely what one meant.
                    print(
                        f"train.py: warning: no replay buffer beside {start} ({replay.name}); "
                        "the run goes on with an empty one (keep_replay_buffers keeps the "
                        "newest checkpoint's only)",
                        file=sys.stderr,
                    )
            else:
                s = cfg.sac
                model = algo.SAC(
                    "MultiInputPolicy" if not cfg.env.observation.flatten else "MlpPolicy",
                    env,
                    learning_rate=s.learning_rate,
                    buffer_size=s.buffer_size,
                    batch_size=s.batch_size,
                    gamma=s.gamma,
                    tau=s.tau,
                    train_freq=s.train_freq,
                    gradient_steps=s.gradient_steps,
                    learning_starts=s.learning_starts,
                    # SBX takes a fixed coefficient only as a float (SB3 as either).
                    ent_coef=(
                        float(s.ent_coef)
                        if s.algo == "sbx" and not s.ent_coef.startswith("auto")
                        else s.ent_coef
                    ),
                    policy_kwargs=_policy_kwargs(s),
                    tensorboard_log=str(run_dir / "tb"),
                    seed=cfg.seed,
                    verbose=0,
                )
            demos: dict[str, float] = {}
            if resume is None and cfg.demo_steps:
                t_demo = time.time()
                demos = collect_demonstrations(model, cfg, cfg.demo_steps, stop.requested)
                demos["demo_wall_time_s"] = round(time.time() - t_demo, 1)
                (run_dir / "demos.json").write_text(json.dumps(demos, indent=2) + "\n")
            checkpoints = CheckpointCallback(
                save_freq=max(1, cfg.checkpoint_every // cfg.n_envs),
                save_path=str(run_dir / "checkpoints"),
                name_prefix="model",
                save_replay_buffer=True,
            )
            # Wall time trained before this segment: at the checkpoint resumed from, or the
            # run's meta (a run older than the checkpoints' times); demonstrations count.
            offset = (checkpoint_time(resume) if resume is not None else None) or (
                float(previous.get("wall_time_s", 0.0))
                + float(previous.get("demo_wall_time_s", 0.0))
                + float(demos.get("demo_wall_time_s", 0.0))
            )
            clock = TrainClock(offset)  # the checkpoints' and the evaluations' time
            own = [
                StopOnRequest(stop.requested),
                checkpoints,
                CheckpointTimes(run_dir / "checkpoints", checkpoints.save_freq, clock),
                EpisodeStatsCallback(),
            ]
            if cfg.sac.store_action == "executed" and cfg.monitored():
                own.append(StoreExecutedActions())
            if cfg.keep_replay_buffers:
                own.append(PruneReplayBuffers(run_dir / "checkpoints", cfg.keep_replay_buffers))
            if cfg.curriculum:
                stages = [cfg.stage_env(i) for i in range(len(cfg.curriculum))] + [cfg.env]
                own.append(Curriculum([st.until for st in cfg.curriculum], stages))
            if cfg.eval_every:
                own.append(
                    PeriodicEval(
                        cfg.evaluation_env().to_dict(),
                        run_dir,
                        cfg.eval_every,
                        cfg.eval_episodes,
                        cfg.eval_seed,
                        stop=stop.requested,
                        clock=clock,
                    )
                )
            t0 = time.time()
            # A resumed run goes on to total_steps; a fresh one or a fine-tune counts from 0.
            remaining = cfg.total_steps - model.num_timesteps if resume else cfg.total_steps
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList([*own, *callbacks]),
                reset_num_timesteps=resume is None,
                progress_bar=progress_bar,
                tb_log_name="sac",
            )
            wall = round(time.time() - t0, 1)
            stopped: dict[str, str] = {}
            # A signal during the last step stops nothing: the run is complete.
            if stop.received and model.num_timesteps < cfg.total_steps:
                saved = _save_checkpoint(model, run_dir)
                write_checkpoint_time(saved, int(model.num_timesteps), clock.elapsed())
                stopped = {"stopped_by": stop.received, "resume_from": str(saved)}
            with _replacing(run_dir / "model.zip") as fh:
                model.save(fh)
        finally:
            env.close()
        steps = int(model.num_timesteps)
        if resume is None:
            meta = {
                "git_commit": _git_commit(),
                "seed": cfg.seed,
                "num_timesteps": steps,
                "wall_time_s": wall,
                **loaded,
                **demos,
                **stopped,
            }
        else:
            meta = previous
            for key in ("stopped_by", "resume_from"):
                meta.pop(key, None)
            record = {
                "from": str(resume),
                "replay_buffer": loaded["replay_buffer"],
                "at_steps": int(data.get("num_timesteps", 0)),
                "num_timesteps": steps,
                "total_steps": cfg.total_steps,
                "changes": {k: list(v) for k, v in changes.items()},
                "command": " ".join(sys.argv),
                "git_commit": _git_commit(),
                "wall_time_s": wall,
                **stopped,
            }
            meta.update(
                num_timesteps=steps,
                wall_time_s=round(float(meta.get("wall_time_s", 0.0)) + wall, 1),
                resumes=[*meta.get("resumes", []), record],
                **stopped,
            )
        _write_json(run_dir / "meta.json", meta)
    return run_dir
