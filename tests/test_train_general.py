"""Training-config parts for generated homes: the evaluation's own env, pruned replay buffers."""

from __future__ import annotations

from pathlib import Path

import pytest

from lim2n.config import ConfigError, from_dict
from lim2n.policies.callbacks import PruneReplayBuffers
from lim2n.policies.sac import TrainConfig

CONFIGS = Path(__file__).resolve().parent.parent / "configs"


def test_eval_env_changes_only_the_evaluation() -> None:
    cfg = from_dict(
        TrainConfig,
        {"eval_env": {"world": {"generated_share": 1.0, "generated_seeds": [10**6, 10**6 + 10]}}},
    )
    assert cfg.env.world.generated_share == 0.0
    held = cfg.evaluation_env().world
    assert held.generated_share == 1.0 and held.generated_seeds == (10**6, 10**6 + 10)


def test_eval_env_may_not_change_what_the_policy_is_bound_to() -> None:
    with pytest.raises(ConfigError, match=r"eval_env changes .*lidar"):
        from_dict(TrainConfig, {"eval_env": {"lidar": {"num_beams": 180}}})
    with pytest.raises(ConfigError, match="eval_env"):
        from_dict(TrainConfig, {"eval_env": {"world": {"generated_seeds": [3, 1]}}})


def test_general_config_holds_out_its_evaluation_homes() -> None:
    cfg = TrainConfig.load(CONFIGS / "sac_general.yaml")
    lo, hi = cfg.env.world.generated_seeds
    held_lo, held_hi = cfg.evaluation_env().world.generated_seeds
    assert hi <= held_lo or held_hi <= lo, "evaluation homes overlap the training homes"
    assert cfg.env.world.generated_share > 0 and cfg.evaluation_env().world.generated_share == 1


def test_prune_keeps_the_newest_replay_buffers(tmp_path: Path) -> None:
    for steps in (25_000, 50_000, 100_000, 75_000):
        (tmp_path / f"model_replay_buffer_{steps}_steps.pkl").write_bytes(b"x")
        (tmp_path / f"model_{steps}_steps.zip").write_bytes(b"x")
    prune = PruneReplayBuffers(tmp_path, keep=2, every=1)
    assert prune._on_step()
    left = sorted(p.name for p in tmp_path.glob("model_replay_buffer_*"))
    assert left == ["model_replay_buffer_100000_steps.pkl", "model_replay_buffer_75000_steps.pkl"]
    assert len(list(tmp_path.glob("model_*_steps.zip"))) == 4, "the models stay"


def test_a_resumed_evaluation_keeps_its_grid_and_its_best(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from lim2n.policies.callbacks import PeriodicEval

    (tmp_path / "eval.csv").write_text(
        "timesteps,success_rate,collision,alpha,beta,gamma,timeout,eval_s,train_wall_s\n"
        "25000,0.5,0.1,0,0,0,0,1.0,100.0\n50000,0.4,0.2,0,0,0,0,1.0,200.0\n"
    )
    callback = PeriodicEval({}, tmp_path, 25_000, 1, 0)
    callback.model = SimpleNamespace(num_timesteps=62_500)  # type: ignore[assignment]
    callback.on_training_start({}, {})
    assert callback.last == 50_000, "the next evaluation at 75k, not at once"
    assert callback.best == (0.5, -0.1)


def test_checkpoints_and_evaluations_read_one_clock() -> None:
    from lim2n.policies.callbacks import CheckpointTimes, PeriodicEval, TrainClock

    clock = TrainClock(offset=100.0)
    clock.start()
    at = clock._t0 + 5.0
    assert clock.elapsed(at) == 105.0
    times = CheckpointTimes(Path("."), 10, clock)
    evaluation = PeriodicEval({}, Path("."), 25_000, 1, 0, clock=clock)
    assert times.clock is evaluation.clock is clock
    assert PeriodicEval({}, Path("."), 25_000, 1, 0).clock.offset == 0.0
