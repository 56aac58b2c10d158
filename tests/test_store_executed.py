"""Training with the people monitor on: the replay buffer keeps what the base executed."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback

from lim2n.config import ConfigError, from_dict
from lim2n.policies.callbacks import StoreExecutedActions, executed_actions
from lim2n.policies.sac import (
    SACConfig,
    TrainConfig,
    collect_demonstrations,
    make_vec_env,
    resume_changes,
    train,
)

# A small apartment run, crowded enough that the monitor steps in within a few hundred steps.
CROWDED = {"pedestrians": {"count": 8, "orca_robot_margin": 0.0}, "shield": {"enabled": True}}


def tiny(folder: Any, store: str, monitor: bool = True, **changes: Any) -> TrainConfig:
    env = {**CROWDED, "max_steps": 100} if monitor else {"max_steps": 100}
    return from_dict(
        TrainConfig,
        {
            "total_steps": 120,
            "n_envs": 1,
            "vec_env": "dummy",
            "eval_every": 0,
            "checkpoint_every": 1000,
            "out_dir": str(folder),
            "run_name": "run",
            "env": env,
            "sac": {
                "store_action": store,
                "learning_starts": 50,
                "batch_size": 16,
                "buffer_size": 1000,
                "net_arch": [16, 16],
            },
            **changes,
        },
    )


class Monitored(gym.Env):
    """An env whose 'monitor' halves and flips every other step's action (as info says)."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(3, np.float32), {}

    def step(self, action: Any) -> Any:
        self.t += 1
        changed = self.t % 2 == 0
        executed = -0.5 * np.asarray(action, float) if changed else np.asarray(action, float)
        info = {"shield": "turned" if changed else "", "executed_action": executed.tolist()}
        obs = np.full(3, self.t / 10, np.float32)
        return obs, float(-np.sum(executed**2)), False, self.t >= 10, info


class Record(BaseCallback):
    """What each step sent to the env and what info said was executed (runs after the
    callback under test, before SB3 stores the step)."""

    def __init__(self) -> None:
        super().__init__()
        self.sent: list[np.ndarray] = []
        self.executed: list[list[float]] = []

    def _on_step(self) -> bool:
        self.sent.append(np.array(self.locals["actions"][0]))
        self.executed.append(self.locals["infos"][0]["executed_action"])
        return True


@pytest.mark.parametrize("store", [True, False])
def test_the_buffer_keeps_the_executed_action_of_a_changed_step(store: bool) -> None:
    model = SAC("MlpPolicy", Monitored(), learning_starts=100, buffer_size=100, seed=0)
    record = Record()
    callbacks = [StoreExecutedActions(), record] if store else [record]
    model.learn(total_timesteps=30, callback=callbacks)
    stored = model.replay_buffer.actions[:30, 0]
    sent = np.array(record.sent)
    executed = np.array(record.executed)
    assert not np.allclose(sent, executed)  # the monitor did change steps
    np.testing.assert_allclose(stored, executed if store else sent, atol=1e-6)


def test_executed_actions_replaces_only_the_changed_rows() -> None:
    actions = np.array([[0.5, 0.5], [0.1, -0.2]])
    infos = [
        {"shield": "", "executed_action": [9.0, 9.0]},
        {"shield": "slowed", "executed_action": [0.05, -0.2]},
    ]
    out = executed_actions(actions, infos)
    np.testing.assert_array_equal(out, [[0.5, 0.5], [0.05, -0.2]])
    np.testing.assert_array_equal(actions, [[0.5, 0.5], [0.1, -0.2]])  # not written over
    assert executed_actions(actions, [{}, {"shield": ""}]) is actions


def test_store_action_is_checked() -> None:
    with pytest.raises(ConfigError, match="store_action"):
        SACConfig(store_action="both")
    # The penalty for the policy's unsafe action must not land on the monitor's safe one.
    with pytest.raises(ConfigError, match=r"executed with reward\.monitor in env"):
        from_dict(
            TrainConfig,
            {"env": {**CROWDED, "reward": {"monitor": -0.1}}, "sac": {"store_action": "executed"}},
        )
    from_dict(TrainConfig, {"env": {**CROWDED, "reward": {"monitor": -0.1}}})  # policy: fine
    # Without the monitor the penalty is never paid, so nothing to refuse.
    from_dict(
        TrainConfig, {"env": {"reward": {"monitor": -0.1}}, "sac": {"store_action": "executed"}}
    )
    # A step back is no action the policy has: training with it is refused.
    backing = {**CROWDED, "shield": {"enabled": True, "reverse": 0.3}}
    with pytest.raises(ConfigError, match=r"shield\.reverse in env"):
        from_dict(TrainConfig, {"env": backing})
    from_dict(TrainConfig, {"env": {"shield": {"reverse": 0.3}}})  # the monitor off: fine


class Probe(BaseCallback):
    """The callbacks the run's learn got (what collect_rollouts calls each step)."""

    names: ClassVar[list[str]] = []

    def _on_step(self) -> bool:
        Probe.names = [type(c).__name__ for c in self.locals["callback"].callbacks]
        return True


@pytest.mark.parametrize(
    ("store", "monitor", "added"),
    [("executed", True, True), ("policy", True, False), ("executed", False, False)],
)
def test_train_stores_executed_actions_only_when_asked_and_monitored(
    tmp_path: Any, store: str, monitor: bool, added: bool
) -> None:
    Probe.names = []
    train(tiny(tmp_path, store, monitor), progress_bar=False, callbacks=[Probe()])
    assert ("StoreExecutedActions" in Probe.names) is added
    assert "Probe" in Probe.names


def test_demonstrations_store_the_executed_action(tmp_path: Any) -> None:
    buffers = {}
    for store in ("policy", "executed"):
        cfg = tiny(tmp_path / store, store)
        env = make_vec_env(cfg, in_process=True)
        model = SAC(
            "MlpPolicy" if cfg.env.observation.flatten else "MultiInputPolicy",
            env,
            buffer_size=1000,
            seed=0,
        )
        collect_demonstrations(model, cfg, 300)
        buffers[store] = model.replay_buffer
        env.close()
    policy, executed = buffers["policy"], buffers["executed"]
    # The same episodes (the stored action does not steer them): only changed rows differ.
    np.testing.assert_array_equal(policy.rewards[:300], executed.rewards[:300])
    differ = np.any(policy.actions[:300] != executed.actions[:300], axis=-1)
    assert differ.any() and not differ.all()


def test_a_resume_may_change_store_action(tmp_path: Any) -> None:
    run, cfg = tiny(tmp_path, "policy"), tiny(tmp_path, "executed")
    assert resume_changes(run, cfg, tmp_path / "none.zip", {}) == {
        "sac.store_action": ("policy", "executed")
    }
