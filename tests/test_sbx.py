"""sac.algo: sbx (SBX, SB3's SAC in JAX): tiny runs, checkpoints, resume, fine-tune,
demonstrations, Ctrl-C saving, and models of both kinds loaded through one loader."""

from __future__ import annotations

import json
import os
import signal
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lim2n.config import ConfigError
from lim2n.policies.sac import SACConfig, TrainConfig, train
from lim2n.policies.sb3 import deterministic, load_sac, model_kind

pytest.importorskip("stable_baselines3")
pytest.importorskip("sbx")

ROOT = Path(__file__).parent.parent
SHIPPED = ROOT / "models" / "sac_lim2n.zip"


def tiny_sbx(out: Path, name: str, steps: int = 300, **fields: Any) -> TrainConfig:
    """configs/sac.yaml cut down to seconds, trained by SBX: one in-process env, episodes
    of 50 steps, a [32, 32] SAC that learns after 100 steps."""
    cfg = TrainConfig.load(
        ROOT / "configs" / "sac.yaml",
        {"total_steps": steps, "n_envs": 1, "out_dir": str(out), "run_name": name},
    )
    sac = replace(
        cfg.sac,
        algo="sbx",
        net_arch=(32, 32),
        learning_starts=100,
        batch_size=32,
        buffer_size=1000,
    )
    return replace(cfg, env=replace(cfg.env, max_steps=50), sac=sac, vec_env="dummy", **fields)


@pytest.fixture(scope="module")
def sbx_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[TrainConfig, Path]:
    """One SBX run of 300 steps (100 of planner demonstrations first), evaluated and
    checkpointed at 150 and 300."""
    out = tmp_path_factory.mktemp("sbx")
    cfg = tiny_sbx(out, "x", eval_every=150, eval_episodes=1, checkpoint_every=150, demo_steps=100)
    return cfg, train(cfg, progress_bar=False)


def test_algo_is_checked_and_sbx_refuses_the_torch_extractor(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"sac\.algo must be 'sb3' or 'sbx', got 'jax'"):
        SACConfig(algo="jax")
    bad = tmp_path / "cnn.yaml"
    bad.write_text("sac: {algo: sbx, extractor: cnn1d}\n")
    with pytest.raises(ConfigError, match=r"sac\.extractor: cnn1d is a torch extractor.*sbx"):
        TrainConfig.load(bad)
    assert SACConfig().algo == "sb3"


def test_sbx_run_writes_its_folder_and_drives_deterministically(
    sbx_run: tuple[TrainConfig, Path],
) -> None:
    import gymnasium as gym
    import sbx

    from lim2n.bench import evaluate
    from lim2n.policies.registry import PolicyRef

    cfg, run = sbx_run
    for name in ("config.yaml", "command.txt", "meta.json", "model.zip", "best_model.zip"):
        assert (run / name).is_file()
    assert "algo: sbx" in (run / "config.yaml").read_text()
    rows = (run / "eval.csv").read_text().splitlines()
    assert len(rows) == 3  # header, 150 and 300
    demos = json.loads((run / "demos.json").read_text())
    assert demos["demo_steps"] == 100
    ckpts = sorted((run / "checkpoints").glob("model_*_steps.zip"))
    assert [c.name for c in ckpts] == ["model_150_steps.zip", "model_300_steps.zip"]
    assert (run / "checkpoints" / "model_replay_buffer_300_steps.pkl").is_file()
    assert model_kind(run / "model.zip") == "sbx"

    model = load_sac(run / "model.zip")
    assert isinstance(model, sbx.SAC) and model.num_timesteps == 300
    assert model.policy_kwargs["net_arch"] == [32, 32]

    ref = PolicyRef(str(run / "model.zip"))
    assert ref.is_model and ref.env_config() == cfg.env
    env = gym.make("lim2n/Nav-v0", config=cfg.env.to_dict())
    act = ref.make(env)
    obs, _ = env.reset(seed=3)
    first = act(obs)
    assert env.action_space.contains(first.astype(np.float32))
    np.testing.assert_array_equal(act(obs), first)  # same obs, same action
    np.testing.assert_allclose(first, model.predict(obs, deterministic=True)[0], atol=1e-6)
    np.testing.assert_array_equal(deterministic(model)(obs), first)
    result = evaluate(str(run / "model.zip"), episodes=1, seed=0)
    assert result["episodes"] == 1
    # The hardware bridge and the browser UI load it as they load an SB3 model.
    from lim2n.hw.controller import load_sb3_policy

    np.testing.assert_array_equal(load_sb3_policy(run / "model.zip")(obs), first)
    pytest.importorskip("fastapi")
    from lim2n.ui.app import check_policy

    assert check_policy(str(run / "model.zip")).is_model


def test_sbx_resume_goes_on_and_the_kind_is_bound_to_the_model(
    sbx_run: tuple[TrainConfig, Path],
) -> None:
    cfg, run = sbx_run
    ckpt = run / "checkpoints" / "model_150_steps.zip"
    sb3_cfg = replace(cfg, sac=replace(cfg.sac, algo="sb3"))
    with pytest.raises(ConfigError, match=r"an sbx model .*config says sac\.algo: sb3"):
        train(sb3_cfg, resume=ckpt)
    with pytest.raises(ConfigError, match=r"init_from .*an sbx model .*set sac\.algo: sbx"):
        train(replace(sb3_cfg, run_name="lost", init_from=str(ckpt)))
    assert not (run.parent / "lost").exists()  # refused before anything was written

    resumed = train(replace(cfg, total_steps=400), resume=ckpt, progress_bar=False)
    assert resumed == run
    meta = json.loads((run / "meta.json").read_text())
    record = meta["resumes"][-1]
    assert meta["num_timesteps"] == 400 and record["at_steps"] == 150
    assert record["replay_buffer"].endswith("model_replay_buffer_150_steps.pkl")
    assert load_sac(run / "model.zip").num_timesteps == 400


def test_sbx_fine_tune_starts_from_a_checkpoint(sbx_run: tuple[TrainConfig, Path]) -> None:
    cfg, run = sbx_run
    ckpt = run / "checkpoints" / "model_300_steps.zip"
    tuned = train(
        replace(cfg, run_name="tuned", init_from=str(ckpt), total_steps=60, eval_every=0),
        progress_bar=False,
    )
    before, after = load_sac(ckpt), load_sac(tuned / "model.zip")
    assert after.learning_starts == 0  # its buffer came with it
    assert after._n_updates == before._n_updates + 60


def test_sbx_run_stopped_by_sigint_saves_a_checkpoint_to_resume(tmp_path: Path) -> None:
    from stable_baselines3.common.callbacks import BaseCallback

    class Interrupt(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == 120:
                os.kill(os.getpid(), signal.SIGINT)
            return True

    cfg = tiny_sbx(tmp_path, "stopped", steps=100_000, eval_every=0, checkpoint_every=10_000)
    cfg = replace(cfg, sac=replace(cfg.sac, ent_coef="0.1"))  # a fixed coefficient, too
    run = train(cfg, progress_bar=False, callbacks=[Interrupt()])
    meta = json.loads((run / "meta.json").read_text())
    assert meta["stopped_by"] == "SIGINT" and meta["num_timesteps"] == 121
    assert model_kind(meta["resume_from"]) == "sbx"
    model = load_sac(meta["resume_from"])
    assert model.num_timesteps == 121 and model.ent_coef_init == 0.1


def test_sb3_models_still_load_and_an_sbx_one_needs_sbx(
    sbx_run: tuple[TrainConfig, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    from stable_baselines3 import SAC

    assert model_kind(SHIPPED) == "sb3"
    model = load_sac(SHIPPED, device="cpu")
    assert type(model) is SAC
    cfg, run = sbx_run
    # The other way round: an SB3 model under a config that says sbx.
    with pytest.raises(ConfigError, match=r"an sb3 model .*config says sac\.algo: sbx"):
        train(replace(cfg, run_name="lost", init_from=str(SHIPPED)))
    assert not (run.parent / "lost").exists()
    monkeypatch.setitem(sys.modules, "sbx", None)  # as if sbx-rl were not installed
    with pytest.raises(ImportError, match=r"pip install 'lim2n\[sbx\]'"):
        load_sac(run / "model.zip")


def test_jax_is_held_to_one_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    from lim2n.policies.sb3 import hold_jax_to_one_thread, import_sbx

    if not hasattr(os, "sched_getaffinity"):
        pytest.skip("no CPU affinity on this platform")
    cores = os.sched_getaffinity(0)
    import_sbx()
    assert "--xla_cpu_multi_thread_eigen=false" in os.environ["XLA_FLAGS"].split()
    # The backend started on one core; then every thread got all the cores back.
    tasks = Path("/proc/self/task").iterdir()
    assert {frozenset(os.sched_getaffinity(int(t.name))) for t in tasks} == {frozenset(cores)}
    monkeypatch.setenv("XLA_FLAGS", "--xla_dump_to=/tmp/x")
    assert hold_jax_to_one_thread() is False  # JAX was started before: too late for flags
    assert os.environ["XLA_FLAGS"].split() == [
        "--xla_dump_to=/tmp/x",
        "--xla_cpu_multi_thread_eigen=false",
    ]
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=true")
    hold_jax_to_one_thread()
    assert os.environ["XLA_FLAGS"] == "--xla_cpu_multi_thread_eigen=true"  # set: it stays
