"""train.py and evaluate.py: a tiny SAC run, resume, and seeded evaluation."""

import contextlib
import importlib.util
import io
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from lim2n.bench import evaluate
from lim2n.config import ConfigError
from lim2n.policies.sac import TrainConfig, train

ROOT = Path(__file__).parent.parent


def test_evaluate_is_seeded_and_summarises() -> None:
    a = evaluate("gap", {"max_steps": 60}, episodes=3, seed=5)
    b = evaluate("gap", {"max_steps": 60}, episodes=3, seed=5)
    assert a == b
    assert a["completed"] + a["collision"] + a["timeout"] == pytest.approx(1.0)
    assert a["success_rate"] <= a["completed"]
    assert len(a["runs"]) == 3
    with pytest.raises(ValueError, match="use 'planner', 'gap', 'random' or an existing SB3 SAC"):
        evaluate("nonsense", episodes=1)


def test_train_config_overrides_and_errors(tmp_path: Path) -> None:
    cfg = TrainConfig.load(ROOT / "configs" / "sac.yaml", {"total_steps": 123, "seed": None})
    assert cfg.total_steps == 123 and cfg.seed == 0
    assert cfg.env.observation.types["scan"]["sectors"] == 90
    bad = tmp_path / "bad.yaml"
    bad.write_text("sac: {learning_rat: 0.1}\n")
    with pytest.raises(ConfigError, match=r"unknown key sac\.learning_rat"):
        TrainConfig.load(bad)


def tiny_run(
    config: str, out: Path, name: str, steps: int, n_envs: int, max_steps: int, **fields: Any
) -> TrainConfig:
    """A config from ``configs/`` cut down to a run of seconds: short episodes and a small
    SAC that starts learning after 100 steps; ``fields`` replace top-level settings."""
    cfg = TrainConfig.load(
        ROOT / "configs" / config,
        {"total_steps": steps, "n_envs": n_envs, "out_dir": str(out), "run_name": name},
    )
    return replace(
        cfg,
        env=replace(cfg.env, max_steps=max_steps),
        sac=replace(cfg.sac, learning_starts=100, batch_size=32, buffer_size=1000),
        **fields,
    )


def test_tiny_sac_run_writes_run_folder_and_resumes(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    cfg = tiny_run(
        "sac.yaml",
        tmp_path,
        "t",
        300,
        1,
        50,
        eval_every=150,
        eval_episodes=2,
        checkpoint_every=150,
    )
    run = train(cfg, progress_bar=False)
    for name in ("config.yaml", "command.txt", "meta.json", "model.zip", "best_model.zip"):
        assert (run / name).is_file()
    rows = (run / "eval.csv").read_text().splitlines()
    assert rows[0].startswith("timesteps,success_rate") and len(rows) == 3  # at 150 and 300
    assert rows[0].endswith(",train_wall_s")
    walls = [float(r.rsplit(",", 1)[1]) for r in rows[1:]]
    assert 0 <= walls[0] <= walls[1], "wall time trained so far, growing"
    ckpts = sorted((run / "checkpoints").glob("model_*_steps.zip"))
    assert ckpts
    result = evaluate(str(run / "model.zip"), episodes=1, seed=0)
    assert result["episodes"] == 1
    with pytest.raises(ConfigError, match="exists"):
        train(cfg, progress_bar=False)
    written = (run / "config.yaml").read_bytes()
    with pytest.raises(ConfigError, match=r"changes sac\.batch_size 32 -> 64, which the saved"):
        train(replace(cfg, sac=replace(cfg.sac, batch_size=64)), resume=ckpts[-1])
    resumed = train(
        replace(cfg, total_steps=450, run_name=""), resume=ckpts[-1], progress_bar=False
    )
    assert resumed == run
    # The run's config stays what the model was trained with; the resume is recorded.
    assert (run / "config.yaml").read_bytes() == written
    meta = (run / "meta.json").read_text()
    assert '"num_timesteps": 450' in meta
    # The checkpoint's replay buffer came back with it.
    assert ckpts[-1].name.replace("model_", "model_replay_buffer_").replace(".zip", ".pkl") in meta
    (record,) = json.loads(meta)["resumes"]
    assert record["at_steps"] == 300 and record["changes"] == {"total_steps": [300, 450]}


def test_fine_tune_starts_from_a_model_in_its_own_folder(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import SAC

    cfg = tiny_run("sac.yaml", tmp_path, "base", 200, 1, 50, eval_every=0, checkpoint_every=200)
    base = train(cfg, progress_bar=False)
    ckpt = base / "checkpoints" / "model_200_steps.zip"
    assert ckpt.with_name("model_replay_buffer_200_steps.pkl").is_file()
    with pytest.raises(ConfigError, match="no such model file"):
        train(replace(cfg, run_name="lost", init_from=str(tmp_path / "nope.zip")))
    assert not (tmp_path / "lost").exists()  # refused before anything was written
    # Its replay buffer holds one env per row: two envs would write two per row into it.
    with pytest.raises(ConfigError, match="replay buffer holds rows of 1 envs; set n_envs: 1"):
        train(replace(cfg, run_name="lost", init_from=str(ckpt), n_envs=2))
    assert not (tmp_path / "lost").exists()
    tuned = train(
        replace(cfg, run_name="tuned", init_from=str(ckpt), total_steps=100), progress_bar=False
    )
    assert tuned == tmp_path / "tuned"
    assert '"num_timesteps": 100' in (tuned / "meta.json").read_text()  # its own steps
    before, after = SAC.load(ckpt), SAC.load(tuned / "model.zip")
    # It went on from the checkpoint's gradient updates, and learned from the first step
    # (its buffer came with it), not after learning_starts.
    assert after.learning_starts == 0
    assert after._n_updates == before._n_updates + 100


def test_cnn_extractor_builds_and_acts() -> None:
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    import numpy as np
    from stable_baselines3 import SAC

    from lim2n.policies.extractors import ScanCNN

    env = gym.make(
        "lim2n/Nav-v0",
        config={"observation": {"types": {"scan": {"sectors": 90}, "goal": {}, "velocity": {}}}},
    )
    model = SAC(
        "MultiInputPolicy",
        env,
        policy_kwargs={"features_extractor_class": ScanCNN, "net_arch": [32, 32]},
        buffer_size=100,
        learning_starts=10,
        batch_size=8,
    )
    model.learn(30)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(np.asarray(action, dtype=np.float32))
    flat = gym.make("lim2n/Nav-v0", config={"observation": {"flatten": True}})
    with pytest.raises(ValueError, match="needs a Dict observation"):
        ScanCNN(flat.observation_space)  # type: ignore[arg-type]


def test_planner_demonstrations_fill_the_replay_buffer() -> None:
    pytest.importorskip("stable_baselines3")
    import numpy as np
    from stable_baselines3 import SAC

    from lim2n.policies.sac import collect_demonstrations, make_vec_env

    cfg = TrainConfig.load(
        ROOT / "configs" / "sac_path_demo.yaml", {"n_envs": 2, "demo_steps": 400}
    )
    assert cfg.demo_steps == 400

    cfg = replace(cfg, env=replace(cfg.env, max_steps=60))
    model = SAC("MultiInputPolicy", make_vec_env(cfg), buffer_size=1000, learning_starts=0)
    stats = collect_demonstrations(model, cfg, cfg.demo_steps)
    rb = model.replay_buffer
    assert rb.pos == 200  # one row per vector step, two envs a row
    assert stats["demo_episodes"] >= 1
    # Stored actions are the planner's (not random): it drives forward toward the goal.
    assert float(np.mean(rb.actions[:200, :, 0])) > -0.5
    # A finished episode's next observation is its true end, not the next episode's start.
    row, env_i = np.argwhere(rb.dones[:200] > 0)[0]
    assert not np.allclose(
        rb.next_observations["scan"][row, env_i], rb.observations["scan"][row + 1, env_i]
    )
    with pytest.raises(ValueError, match="demo_steps"):
        TrainConfig.load(ROOT / "configs" / "sac.yaml", {"demo_steps": -1})


def test_policy_env_settings_change_the_run_config() -> None:
    from lim2n.bench import policy_env_config

    model = str(ROOT / "models" / "sac_lim2n.zip")
    assert policy_env_config(model, []) is None
    cfg = policy_env_config(model, ["pedestrians.orca_fraction=0", "pedestrians.count=2"])
    assert cfg is not None
    assert cfg.pedestrians.orca_fraction == 0.0 and cfg.pedestrians.count == 2
    assert "path" in cfg.observation.types  # the rest is the model's run config
    with pytest.raises(ConfigError, match="orca_fractio"):
        policy_env_config(model, ["pedestrians.orca_fractio=0"])
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        policy_env_config("gap", ["pedestrians"])


def test_curriculum_stages_reconfigure_the_training_envs(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.callbacks import BaseCallback

    from lim2n.policies.sac import CurriculumStage

    stages = (
        CurriculumStage(until=80, env={"pedestrians": {"count": 0}}),
        CurriculumStage(until=160, env={"pedestrians": {"count": 2}}),
    )
    cfg = tiny_run(
        "sac_path_curriculum.yaml",
        tmp_path,
        "c",
        240,
        2,
        30,
        curriculum=stages,
        demo_steps=0,
        eval_every=0,
        checkpoint_every=1000,
    )
    seen: list[tuple[int, int]] = []

    class Watch(BaseCallback):
        def _on_step(self) -> bool:
            counts = self.training_env.get_attr("crowd")
            if self.locals["dones"].any() or not seen:
                seen.append((self.num_timesteps, max(len(c) for c in counts)))
            return True

    train(cfg, progress_bar=False, callbacks=[Watch()])
    # Episodes of 30 steps: each stage's crowd appears after the episode running at its start
    # (which keeps its people); the first episodes are the first stage's.
    assert all(n == 0 for t, n in seen if t <= 80)
    assert any(n == 2 for t, n in seen if 110 < t <= 160)
    assert all(n == 4 for t, n in seen if t > 200)


def test_curriculum_rejects_what_a_running_env_cannot_change() -> None:
    from lim2n.policies.sac import CurriculumStage

    with pytest.raises(ValueError, match=r"curriculum\[0\]\.env changes lidar"):
        TrainConfig(curriculum=(CurriculumStage(100, {"lidar": {"num_beams": 90}}),))
    with pytest.raises(ValueError, match=r"curriculum\[1\]\.until must be > 100"):
        TrainConfig(curriculum=(CurriculumStage(100), CurriculumStage(50)))
    with pytest.raises(ConfigError, match=r"curriculum\[0\]\.env: .*pedestrians\.cuont"):
        TrainConfig(curriculum=(CurriculumStage(100, {"pedestrians": {"cuont": 1}}),))


def test_reconfigure_changes_what_episodes_draw_and_nothing_fixed() -> None:
    from lim2n.envs import NavEnv

    env = NavEnv({"pedestrians": {"count": 1}, "world": {"num_squares": 0, "num_segments": 0}})
    env.reset(seed=0)
    assert len(env.crowd) == 1 and not env.world.layout.random_squares
    env.reconfigure({"pedestrians": {"count": 3}, "world": {"num_squares": 2, "num_segments": 0}})
    env.step(env.action_space.sample())
    assert len(env.crowd) == 1, "the episode under way keeps its people"
    env.reset(seed=0)
    assert len(env.crowd) == 3 and len(env.world.layout.random_squares) == 2
    with pytest.raises(ValueError, match=r"cannot change observation, world\.map"):
        env.reconfigure({"observation": {"types": {"scan": {}}}, "world": {"map": "station"}})
    assert len(env.crowd) == 3  # the failed call left the env as it was


def evaluate_main(argv: list[str]) -> tuple[int, str]:
    """evaluate.py's main in this process: its exit status and stderr."""
    spec = importlib.util.spec_from_file_location("lim2n_evaluate_script", ROOT / "evaluate.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = module.main(argv)
    return code, err.getvalue()


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--episodes", "0"], "argument --episodes: 0 is out of range; it must be 1 to"),
        (["--policy", "gap", "--episodes", "-2"], "argument --episodes: -2 is out of range"),
        (["--workers", "lots"], "argument --workers: 'lots' is not an integer from 1"),
        (["--seed", "-1"], "argument --seed: -1 is out of range"),
        (["--config", "nope.yaml"], "nope.yaml: no such YAML file"),
        (["--config", "README.md"], "README.md: not valid YAML"),
        (["--map", "nowhere"], "map 'nowhere' has no benchmark tests"),
        (["--policy", "gap", "--map", "apartment", "studio"], "--policy takes one --map"),
        (["--policy", "gap", "--map", "nowhere"], "map 'nowhere'"),
        (["--policy", "README.md"], "policy 'README.md': use 'planner'"),
        (["--method", "magic"], "unknown method 'magic'"),
        (["--told"], "argument --told: expected one argument"),
    ],
)
def test_evaluate_py_refuses_bad_arguments_in_one_line(
    argv: list[str], words: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)
    code, err = evaluate_main(argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("evaluate.py: error: ") and words in err, err
