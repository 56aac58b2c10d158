"""SB3 callbacks: episode reward terms and failure rates, held-out eval, curriculum, clean stop."""

from __future__ import annotations

import csv
import json
import time
from collections import defaultdict, deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from lim2n.envs.config import EnvConfig
from lim2n.metrics import OUTCOME_FLAGS, run_episode, summarise
from lim2n.policies.sb3 import deterministic

# The outcomes logged per training episode (completion without them says little).
FLAGS = {k: v for k, v in OUTCOME_FLAGS.items() if k != "completed"}


class StopOnRequest(BaseCallback):
    """Ends ``learn`` at the step after ``requested()`` turns True, as SB3 ends it when a
    callback's ``_on_step`` returns False: the step's update is done and nothing is torn
    down, so the caller can save the model (``train`` sets a flag from SIGINT and SIGTERM
    rather than raising inside torch)."""

    def __init__(self, requested: Callable[[], bool]) -> None:
        super().__init__()
        self.requested = requested

    def _on_step(self) -> bool:
        return not self.requested()


def changed_action(info: dict[str, Any]) -> list[float] | None:
    """What the base executed at a step the people monitor changed (``info["shield"]``,
    ``info["executed_action"]``); None at a step it let through."""
    executed = info.get("executed_action") if info.get("shield") else None
    return executed or None


def executed_actions(actions: np.ndarray, infos: Any) -> np.ndarray:
    """``actions`` (a row per env, in the action space's units) with each row whose step the
    people monitor changed replaced by what the base executed (:func:`changed_action`); the
    rest as they are. A new array when any row changes."""
    out = actions
    for i, info in enumerate(infos):
        executed = changed_action(info)
        if executed:
            if out is actions:
                out = np.array(actions, copy=True)
            out[i] = np.asarray(executed, dtype=out.dtype).reshape(out[i].shape)
    return out


class StoreExecutedActions(BaseCallback):
    """Makes the replay buffer keep the executed action of each step the people monitor
    changed (:func:`executed_actions`), not the policy's: the transition that happened.

    SB3's ``collect_rollouts`` (which SBX's SAC runs too) calls the callbacks between
    ``env.step`` and ``_store_transition`` with the actions to store in its locals
    (``buffer_actions``, scaled to [-1, 1]); they are rewritten in place there."""

    def _on_step(self) -> bool:
        buffer = self.locals.get("buffer_actions")
        if not isinstance(buffer, np.ndarray):
            from stable_baselines3 import __version__ as sb3_version

            raise RuntimeError(
                "sac.store_action: executed needs SB3's collect_rollouts to expose "
                f"buffer_actions to callbacks, and stable-baselines3 {sb3_version} does "
                "not; use a 2.x release that does, or set sac.store_action: policy"
            )
        for i, info in enumerate(self.locals.get("infos", ())):
            executed = changed_action(info)
            if executed:
                scaled = self.model.policy.scale_action(np.asarray(executed, dtype=np.float64))
                buffer[i] = np.asarray(scaled, dtype=buffer.dtype).reshape(buffer[i].shape)
        return True


class EpisodeStatsCallback(BaseCallback):
    """Logs, over the last ``window`` training episodes, the mean of each reward term per
    episode, the rates of success, collisions and the three failures, and the share of steps
    the people monitor changed (``episode/*``)."""

    def __init__(self, window: int = 100) -> None:
        super().__init__()
        self.window = window
        self.terms: dict[int, dict[str, float]] = defaultdict(lambda: defaultdict(float))
        self.monitored: dict[int, list[int]] = defaultdict(lambda: [0, 0])
        """Per env: steps the people monitor changed, steps, in the episode under way."""
        self.history: deque[dict[str, float]] = deque(maxlen=window)

    def _on_step(self) -> bool:
        infos = self.locals.get("infos", [])
        dones = self.locals.get("dones", np.zeros(len(infos), dtype=bool))
        for i, (info, done) in enumerate(zip(infos, dones, strict=True)):
            for k, v in info.get("reward_terms", {}).items():
                self.terms[i][k] += v
            self.monitored[i][0] += bool(info.get("shield"))
            self.monitored[i][1] += 1
            if done:
                row = {f"reward_{k}": v for k, v in self.terms.pop(i).items()}
                changed, steps = self.monitored.pop(i)
                row["monitor_share"] = changed / steps
                row.update({name: float(info.get(key, False)) for name, key in FLAGS.items()})
                self.history.append(row)
        if self.history and any(dones):
            for key in self.history[0]:
                self.logger.record(f"episode/{key}", float(np.mean([h[key] for h in self.history])))
        return True


class Curriculum(BaseCallback):
    """Moves the training envs to the next curriculum stage as the run passes each of
    ``bounds`` (env steps): stage ``k`` trains in ``envs[k]`` (one more than ``bounds``: the
    last is the full env), which each env takes at its next reset (``NavEnv.reconfigure``).
    Logs ``curriculum/stage``. The stage is set at the start of learning too, so a resumed
    run picks up where it was."""

    def __init__(self, bounds: list[int], envs: list[EnvConfig]) -> None:
        super().__init__()
        self.bounds = bounds
        self.envs = [e.to_dict() for e in envs]
        self.stage = -1

    def _apply(self) -> None:
        stage = sum(self.num_timesteps >= b for b in self.bounds)
        if stage != self.stage:
            self.stage = stage
            self.training_env.env_method("reconfigure", self.envs[stage])
        self.logger.record("curriculum/stage", stage)

    def _on_training_start(self) -> None:
        self._apply()

    def _on_step(self) -> bool:
        self._apply()
        return True


class TrainClock:
    """The wall time a run has trained: ``offset`` (earlier segments, demonstrations) plus
    the seconds since :meth:`start`. One clock for a run's callbacks, so that a checkpoint's
    time and an evaluation's read the same time."""

    def __init__(self, offset: float = 0.0) -> None:
        self.offset = offset
        self._t0 = time.time()

    def start(self) -> None:
        """Start this segment (at the start of learning; starting again restarts it)."""
        self._t0 = time.time()

    def elapsed(self, at: float | None = None) -> float:
        """Seconds trained up to ``at`` (a ``time.time()``; default now)."""
        return self.offset + (time.time() if at is None else at) - self._t0


class PeriodicEval(BaseCallback):
    """Every ``every`` env steps, runs ``episodes`` episodes on held-back seeds with the
    deterministic policy; logs ``eval/*``, appends to ``eval.csv`` (with the wall time trained
    so far, evaluations included: held-out success per hour) and keeps the best model
    (highest success rate, then fewest collisions) as ``best_model.zip``. Once ``stop()``
    turns True it evaluates no more, and drops an evaluation it is in the middle of (the run
    is stopping; a part of the episodes is no score)."""

    def __init__(
        self,
        env_config: dict[str, Any],
        run_dir: Path,
        every: int,
        episodes: int,
        seed: int,
        stop: Callable[[], bool] = lambda: False,
        clock: TrainClock | None = None,
    ) -> None:
        super().__init__()
        self.stop = stop
        self.clock = clock or TrainClock()
        """The run's wall time trained (earlier segments and demonstrations in its offset):
        ``eval.csv``'s ``train_wall_s``, shared with the checkpoints' times."""
        self.env_config = env_config
        self.run_dir = run_dir
        self.every = every
        self.episodes = episodes
        self.seed = seed
        self.best: tuple[float, float] | None = None
        self.last = 0
        self._env: gym.Env[Any, Any] | None = None

    def _on_training_start(self) -> None:
        self.clock.start()
        # A resumed run evaluates on its own grid of steps, and its best model stays the
        # best until a later evaluation beats it.
        if self.every:
            self.last = self.num_timesteps - self.num_timesteps % self.every
        path = self.run_dir / "eval.csv"
        if path.is_file():
            with path.open(newline="") as fh:
                rows = list(csv.DictReader(fh))
            # Rows past the checkpoint resumed from belong to a future this run left.
            scores = [
                (float(r["success_rate"]), -float(r["collision"]))
                for r in rows
                if int(r["timesteps"]) <= self.num_timesteps
            ]
            self.best = max(scores, default=None)

    def _on_step(self) -> bool:
        if self.num_timesteps - self.last < self.every or self.stop():
            return True
        self.last = self.num_timesteps
        if self._env is None:
            self._env = gym.make("lim2n:lim2n/Nav-v0", config=self.env_config)
        model = self.model
        act = deterministic(model)
        t0 = time.time()
        runs = []
        for k in range(self.episodes):
            if self.stop():
                return True
            runs.append(run_episode(self._env, act, self.seed + k))
        summary = summarise(runs)
        for key in ("success_rate", "collision", "alpha", "beta", "gamma", "timeout"):
            self.logger.record(f"eval/{key}", summary[key])
        if summary["monitor_share"]:  # the people monitor ran and changed commands
            self.logger.record("eval/monitor_share", summary["monitor_share"])
        path = self.run_dir / "eval.csv"
        fresh = not path.exists()
        with path.open("a", newline="") as fh:
            writer = csv.writer(fh)
            if fresh:
                writer.writerow(
                    [
                        "timesteps",
                        "success_rate",
                        "collision",
                        "alpha",
                        "beta",
                        "gamma",
                        "timeout",
                        "eval_s",
                        "train_wall_s",
                    ]
                )
            writer.writerow(
                [self.num_timesteps]
                + [
                    round(summary[k], 4)
                    for k in ("success_rate", "collision", "alpha", "beta", "gamma", "timeout")
                ]
                + [round(time.time() - t0, 1), round(self.clock.elapsed(t0), 1)]
            )
        score = (summary["success_rate"], -summary["collision"])
        if self.best is None or score > self.best:
            self.best = score
            model.save(self.run_dir / "best_model.zip")
        return True


class PruneReplayBuffers(BaseCallback):
    """After each step, deletes the replay buffers of all but the newest ``keep`` checkpoints
    in ``folder``. A resume needs the newest only, and a buffer of 500k transitions is about
    half a gigabyte: kept at every checkpoint, a long run fills the disk. The model
    checkpoints stay."""

    def __init__(self, folder: Path, keep: int = 1, every: int = 500) -> None:
        super().__init__()
        self.folder = folder
        self.keep = keep
        self.every = every

    def _on_step(self) -> bool:
        if self.n_calls % self.every:
            return True
        buffers = list(self.folder.glob("model_replay_buffer_*_steps.pkl"))
        if len(buffers) <= self.keep:
            return True

        def steps(path: Path) -> int:
            digits = path.stem.removeprefix("model_replay_buffer_").removesuffix("_steps")
            return int(digits) if digits.isdigit() else -1

        buffers.sort(key=steps)
        for old in buffers[: -self.keep]:
            old.unlink(missing_ok=True)
        return True


def checkpoint_time(checkpoint: Path) -> float | None:
    """The wall time trained up to ``checkpoint`` (``model_N_steps.zip``), from the
    ``model_N_steps.json`` written beside it; None when there is none (an older run)."""
    path = checkpoint.with_suffix(".json")
    try:
        value = json.loads(path.read_text()).get("train_wall_s")
    except (OSError, ValueError, AttributeError):
        return None
    return float(value) if isinstance(value, int | float) else None


def write_checkpoint_time(checkpoint: Path, steps: int, wall: float) -> None:
    """Write ``model_N_steps.json`` beside ``checkpoint``: its steps and the wall time
    trained so far, which a resume from it counts on from (a crash leaves no meta.json)."""
    data = {"num_timesteps": steps, "train_wall_s": round(wall, 1)}
    checkpoint.with_suffix(".json").write_text(json.dumps(data) + "\n")


class CheckpointTimes(BaseCallback):
    """Beside each checkpoint the CheckpointCallback saves (every ``every`` calls), the wall
    time trained so far, read from ``clock``."""

    def __init__(self, folder: Path, every: int, clock: TrainClock) -> None:
        super().__init__()
        self.folder = folder
        self.every = every
        self.clock = clock

    def _on_training_start(self) -> None:
        self.clock.start()

    def _on_step(self) -> bool:
        if self.n_calls % self.every == 0:
            path = self.folder / f"model_{self.num_timesteps}_steps.zip"
            write_checkpoint_time(path, self.num_timesteps, self.clock.elapsed())
        return True
