"""Stable-Baselines3 SAC on lim2n/Nav-v0: typed training config, run folders, resumable runs.

torch and stable-baselines3 are imported only when training or loading starts, so the env
library works without them (``pip install 'lim2n[train]'``).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from lim2n.config import ConfigError, deep_update, load_config, to_dict, with_overrides
from lim2n.envs.config import EnvConfig
from lim2n.policies.sb3 import import_sb3, load_sac


@dataclass(frozen=True)
class SACConfig:
    """SAC hyper-parameters (SB3 names and meanings)."""

    learning_rate: float = 3e-4
    buffer_size: int = 300_000
    batch_size: int = 256
    gamma: float = 0.99
    tau: float = 0.005
    train_freq: int = 1
    """Env steps (per env) between updates."""
    gradient_steps: int = 1
    learning_starts: int = 2_000
    ent_coef: str = "auto"
    net_arch: tuple[int, ...] = (256, 256)
    extractor: str = "mlp"
    """Features of the Dict observation: ``mlp`` (SB3's concatenation, then the MLP) or
    ``cnn1d`` (a circular 1D CNN over the scan first; see lim2n.policies.extractors)."""

    def __post_init__(self) -> None:
        if self.extractor not in ("mlp", "cnn1d"):
            raise ValueError(f"sac.extractor must be 'mlp' or 'cnn1d', got {self.extractor!r}")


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
    total_steps: int = 200_000
    """Env steps summed over all envs."""
    n_envs: int = 2
    """Parallel envs."""
    vec_env: str = "subproc"
    """``subproc`` (one process per env) or ``dummy`` (all envs in the training process:
    one core in all, which leaves the other core to a second run)."""
    seed: int = 0
    torch_threads: int = 1
    """torch intra-op threads; 1 lets two runs share two cores well."""
    checkpoint_every: int = 25_000
    """Env steps between checkpoints."""
    eval_every: int = 25_000
    """Env steps between evaluations on held-back seeds (0: none)."""
    eval_episodes: int = 20
    eval_seed: int = 100_000
    """First seed of the held-back evaluation episodes (training uses other seeds)."""
    demo_steps: int = 0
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
    ``sac`` section is then unused) and the replay buffer saved beside it, if any. The run
    gets its own folder and counts its own steps."""
    out_dir: str = "runs"
    run_name: str = ""
    """Run folder name under out_dir; empty: ``sac-<seed>-<timestamp>``."""
    sac: SACConfig = field(default_factory=SACConfig)

    def __post_init__(self) -> None:
        if self.total_steps < 1 or self.n_envs < 1 or self.checkpoint_every < 1:
            raise ValueError("total_steps, n_envs and checkpoint_every must be >= 1")
        if self.demo_steps < 0:
            raise ValueError(f"demo_steps must be >= 0, got {self.demo_steps}")
        if self.vec_env not in ("subproc", "dummy"):
            raise ValueError(f"vec_env must be 'subproc' or 'dummy', got {self.vec_env!r}")
        last = 0
        for i, stage in enumerate(self.curriculum):
            if stage.until <= last:
                raise ValueError(
                    f"curriculum[{i}].until must be > {last} (stages in order), got {stage.until}"
                )
            last = stage.until
            changed = self.env.fixed_changes(self.stage_env(i))
            if changed:
                raise ValueError(
                    f"curriculum[{i}].env changes {', '.join(changed)}; a stage may change only "
                    "what episodes draw, the task, the reward and max_steps"
                )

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


def _policy_kwargs(s: SACConfig) -> dict[str, Any]:
    kwargs: dict[str, Any] = {"net_arch": list(s.net_arch)}
    if s.extractor != "mlp":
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


def run_env_config(model: str | Path) -> EnvConfig | None:
    """The env config a model was trained with, from its run folder's ``config.yaml`` (beside
    the model, or one folder up for a checkpoint); None outside a run folder."""
    path = Path(model)
    for folder in (path.parent, path.parent.parent):
        if (folder / "config.yaml").is_file():
            return TrainConfig.load(folder / "config.yaml").env
    return None


def make_vec_env(cfg: TrainConfig, seed: int | None = None, in_process: bool = False) -> Any:
    """The vectorised training envs (Monitor-wrapped for episode statistics), seeded with
    ``seed`` (default ``cfg.seed``); ``in_process`` forces a DummyVecEnv, whose ``envs`` the
    caller can reach (the planner demonstrations need them)."""
    import_sb3()
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    subproc = cfg.n_envs > 1 and cfg.vec_env == "subproc" and not in_process
    return sb3_make_vec_env(
        "lim2n:lim2n/Nav-v0",
        n_envs=cfg.n_envs,
        seed=cfg.seed if seed is None else seed,
        env_kwargs={"config": cfg.env.to_dict()},
        monitor_kwargs={"info_keywords": ("is_success", "collision")},
        vec_env_cls=SubprocVecEnv if subproc else DummyVecEnv,
    )


def collect_demonstrations(model: Any, cfg: TrainConfig, steps: int) -> dict[str, float]:
    """Drive training episodes (seeds apart from the run's) with the planner and add the
    transitions to ``model``'s replay buffer. Returns the demonstrations' outcome counts."""
    import numpy as np

    from lim2n.policies.planner import PlannerWithCI

    env = make_vec_env(cfg, seed=cfg.seed + 1_000_000, in_process=True)
    planners = [PlannerWithCI(e) for e in env.envs]
    obs = env.reset()
    episodes = successes = 0
    for _ in range(max(1, steps // cfg.n_envs)):
        actions = np.stack([p(None) for p in planners])
        step: Any = env.step(actions)
        new_obs, rewards, dones, infos = step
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
        "demo_steps": float(steps),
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


def train(
    cfg: TrainConfig,
    resume: str | Path | None = None,
    progress_bar: bool = True,
    callbacks: Sequence[Any] = (),
) -> Path:
    """Train SAC; write the run folder and return its path.

    The run folder holds ``config.yaml`` (resolved), ``command.txt``, ``meta.json`` (git
    commit, seed, wall time), ``checkpoints/``, TensorBoard logs in ``tb/`` and
    ``model.zip``. ``resume`` continues from a checkpoint or model zip inside a run folder.
    ``callbacks`` (SB3 callbacks) run after the run's own.
    """
    sb3 = import_sb3()
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from lim2n.policies.callbacks import Curriculum, EpisodeStatsCallback, PeriodicEval

    torch.set_num_threads(cfg.torch_threads)
    # The model to load: the checkpoint a resumed run continues, or the one a fine-tune
    # starts from; checked before anything is written.
    resume = Path(resume) if resume is not None else None
    start = resume or (Path(cfg.init_from) if cfg.init_from else None)
    if start is not None and not start.is_file():
        if resume is not None:
            raise ConfigError(f"--resume {resume}: no such checkpoint file")
        raise ConfigError(f"init_from {start}: no such model file; train it first")
    if resume is not None:
        run_dir = resume.parent.parent if resume.parent.name == "checkpoints" else resume.parent
        # The resolved config names the folder it continues, whatever the command line said.
        cfg = replace(cfg, out_dir=str(run_dir.parent), run_name=run_dir.name)
    else:
        name = cfg.run_name or f"sac-{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
        run_dir = Path(cfg.out_dir) / name
        if run_dir.exists() and any(run_dir.iterdir()):
            raise ConfigError(f"run folder {run_dir} exists; pick another run_name or --resume")
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))
    with (run_dir / "command.txt").open("a") as fh:
        fh.write(" ".join(sys.argv) + "\n")
    env = make_vec_env(cfg)
    loaded: dict[str, Any] = {}
    if start is not None:
        model = load_sac(start, env=env, tensorboard_log=str(run_dir / "tb"))
        replay = replay_buffer_of(start)
        loaded = {"started_from": str(start), "replay_buffer": None}
        if replay.is_file():
            model.load_replay_buffer(replay)
            loaded["replay_buffer"] = str(replay)
            if resume is None:
                # A fine-tune counts its own steps; its buffer is full, so it learns at once
                # rather than first acting at random for learning_starts steps.
                model.learning_starts = 0
    else:
        s = cfg.sac
        model = sb3.SAC(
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
            ent_coef=s.ent_coef,
            policy_kwargs=_policy_kwargs(s),
            tensorboard_log=str(run_dir / "tb"),
            seed=cfg.seed,
            verbose=0,
        )
    demos: dict[str, float] = {}
    if resume is None and cfg.demo_steps:
        t_demo = time.time()
        demos = collect_demonstrations(model, cfg, cfg.demo_steps)
        demos["demo_wall_time_s"] = round(time.time() - t_demo, 1)
        (run_dir / "demos.json").write_text(json.dumps(demos, indent=2) + "\n")
    checkpoints = CheckpointCallback(
        save_freq=max(1, cfg.checkpoint_every // cfg.n_envs),
        save_path=str(run_dir / "checkpoints"),
        name_prefix="model",
        save_replay_buffer=True,
    )
    own = [checkpoints, EpisodeStatsCallback()]
    if cfg.curriculum:
        stages = [cfg.stage_env(i) for i in range(len(cfg.curriculum))] + [cfg.env]
        own.append(Curriculum([st.until for st in cfg.curriculum], stages))
    if cfg.eval_every:
        own.append(
            PeriodicEval(
                cfg.env.to_dict(), run_dir, cfg.eval_every, cfg.eval_episodes, cfg.eval_seed
            )
        )
    t0 = time.time()
    # A resumed run goes on to total_steps; a fresh one or a fine-tune counts from 0.
    remaining = max(0, cfg.total_steps - model.num_timesteps) if resume else cfg.total_steps
    model.learn(
        total_timesteps=remaining,
        callback=CallbackList([*own, *callbacks]),
        reset_num_timesteps=resume is None,
        progress_bar=progress_bar,
        tb_log_name="sac",
    )
    model.save(run_dir / "model.zip")
    env.close()
    meta = {
        "git_commit": _git_commit(),
        "seed": cfg.seed,
        "num_timesteps": int(model.num_timesteps),
        "wall_time_s": round(time.time() - t0, 1),
        **loaded,
        **demos,
    }
    (run_dir / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
    return run_dir
