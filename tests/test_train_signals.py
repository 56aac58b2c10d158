"""train.py stops cleanly on SIGINT and SIGTERM, resumes honestly, and refuses bad arguments
in one line (issue 17)."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from types import ModuleType
from typing import Any
from unittest import mock

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from lim2n.config import ConfigError
from lim2n.policies.sac import TrainConfig, replay_buffer_of, train
from lim2n.policies.sb3 import model_zip_data

ROOT = Path(__file__).resolve().parents[1]
TRAIN = ROOT / "train.py"


def load_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("lim2n_train_script", TRAIN)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


script = load_script()


def tiny_config(folder: Path, total_steps: int, **changes: Any) -> Path:
    """configs/sac.yaml cut down to seconds: one env, short episodes, a tiny SAC that learns
    after 100 steps, a checkpoint every 100 steps, no evaluation."""
    data = yaml.safe_load((ROOT / "configs" / "sac.yaml").read_text())
    data.update(
        total_steps=total_steps,
        n_envs=1,
        checkpoint_every=100,
        eval_every=0,
        out_dir=str(folder),
        run_name="run",
        **changes,
    )
    data["env"]["max_steps"] = 50
    data["sac"].update(learning_starts=100, batch_size=32, buffer_size=2000, net_arch=[32, 32])
    path = folder / "tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run_main(argv: list[str]) -> tuple[int, str, str]:
    """``train.py``'s main in this process: its exit status, stdout and stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = script.main(argv)
    return code, out.getvalue(), err.getvalue()


def assert_one_line_error(code: int, err: str, *words: str) -> None:
    assert code == 2, err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("train.py: error: ") and "Traceback" not in err
    for word in words:
        assert word in err, err


@contextlib.contextmanager
def no_training() -> Iterator[list[TrainConfig]]:
    """train.py's ``train`` replaced by a recorder: an argument that gets past the checks
    lands here instead of building envs."""
    seen: list[TrainConfig] = []

    def fake(cfg: TrainConfig, **_: Any) -> Path:
        seen.append(cfg)
        return Path("nowhere")

    with mock.patch.object(script, "train", fake):
        yield seen


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A train.py run in a subprocess, sent SIGINT once its first checkpoint is written."""
    pytest.importorskip("stable_baselines3")
    folder = tmp_path_factory.mktemp("signals")
    config = tiny_config(folder, total_steps=100_000)
    run = folder / "run"
    first = run / "checkpoints" / "model_replay_buffer_100_steps.pkl"
    proc = subprocess.Popen(
        [sys.executable, str(TRAIN), "--config", str(config), "--no-progress"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not first.is_file() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert first.is_file(), "no checkpoint was written"
        config_bytes = (run / "config.yaml").read_bytes()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return {"run": run, "code": proc.returncode, "out": out, "err": err, "config": config_bytes}


def test_sigint_saves_the_run_and_prints_how_to_resume(stopped_run: dict[str, Any]) -> None:
    from stable_baselines3 import SAC
    from stable_baselines3.common.save_util import load_from_pkl

    run: Path = stopped_run["run"]
    assert stopped_run["code"] == 0, stopped_run["err"]
    assert "Traceback" not in stopped_run["err"]
    assert "SIGINT: stopping after this step" in stopped_run["err"]
    line = stopped_run["out"].strip().splitlines()[-1]
    assert line.startswith("train.py: stopped by SIGINT at ") and str(run) in line
    meta = json.loads((run / "meta.json").read_text())
    steps = meta["num_timesteps"]
    assert 100 <= steps < 100_000 and meta["stopped_by"] == "SIGINT"
    checkpoint = Path(meta["resume_from"])
    assert checkpoint == run / "checkpoints" / f"model_{steps}_steps.zip"
    assert line.endswith(f"resume with: python train.py --resume {checkpoint} --no-progress")
    assert SAC.load(run / "model.zip").num_timesteps == steps
    assert SAC.load(checkpoint).num_timesteps == steps
    buffer = load_from_pkl(replay_buffer_of(checkpoint))
    assert buffer.pos > 0
    # Every checkpoint, the one saved on the signal too, has the wall time trained to it.
    from lim2n.policies.callbacks import checkpoint_time

    times = [checkpoint_time(c) for c in sorted((run / "checkpoints").glob("model_*_steps.zip"))]
    assert all(t is not None and t >= 0 for t in times)
    assert checkpoint_time(checkpoint) is not None
    assert not list(run.rglob("*.partial"))
    assert (run / "config.yaml").read_bytes() == stopped_run["config"]


def test_resume_without_config_goes_on_with_the_runs_own_config(
    stopped_run: dict[str, Any],
) -> None:
    run: Path = stopped_run["run"]
    meta = json.loads((run / "meta.json").read_text())
    at = meta["num_timesteps"]
    # The command train.py printed, with a shorter run (total_steps may change on resume).
    command = shlex.split(stopped_run["out"].strip().splitlines()[-1].split("resume with: ")[1])
    assert command[:2] == ["python", "train.py"]
    proc = subprocess.run(
        [sys.executable, *command[1:], "--total-steps", str(at + 40)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == f"run folder: {run}"
    assert (run / "config.yaml").read_bytes() == stopped_run["config"]  # never rewritten
    meta = json.loads((run / "meta.json").read_text())
    assert meta["num_timesteps"] == at + 40 and "stopped_by" not in meta
    (record,) = meta["resumes"]
    assert record["from"] == str(run / "checkpoints" / f"model_{at}_steps.zip")
    assert record["at_steps"] == at and record["replay_buffer"]
    assert record["changes"] == {"total_steps": [100_000, at + 40]}
    # The run's tiny network went on, not configs/sac.yaml's.
    assert model_zip_data(run / "model.zip")["policy_kwargs"]["net_arch"] == [32, 32]


def test_resume_refuses_a_config_that_changes_the_model(
    stopped_run: dict[str, Any], tmp_path: Path
) -> None:
    run: Path = stopped_run["run"]
    checkpoint = str(sorted((run / "checkpoints").glob("model_*_steps.zip"))[0])
    before = {p: p.read_bytes() for p in (run / "config.yaml", run / "meta.json")}
    data = yaml.safe_load((run / "config.yaml").read_text())
    data["sac"]["net_arch"] = [16]
    data["env"]["observation"]["types"]["scan"]["sectors"] = 45
    changed = tmp_path / "changed.yaml"
    changed.write_text(yaml.safe_dump(data))
    code, _, err = run_main(["--resume", checkpoint, "--config", str(changed)])
    assert_one_line_error(
        code, err, "sac.net_arch [32, 32] -> [16]", "env.observation", "init_from"
    )
    code, _, err = run_main(["--resume", checkpoint, "--n-envs", "2"])
    assert_one_line_error(code, err, "n_envs (its replay buffer holds rows of 1)")
    code, _, err = run_main(["--resume", checkpoint, "--total-steps", "100"])
    assert_one_line_error(code, err, "the run is at 100 steps", "--total-steps")
    code, _, err = run_main(["--resume", checkpoint, "--run-name", "other"])
    assert_one_line_error(code, err, "--run-name other", "own folder")
    assert {p: p.read_bytes() for p in before} == before  # refused before anything was written


def test_sigterm_in_process_stops_saves_and_a_second_signal_waits(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback

    import lim2n.policies.sac as sac

    class Terminate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == 60:
                os.kill(os.getpid(), signal.SIGTERM)
            return True

    save = sac._save_checkpoint

    def save_interrupted(model: Any, run_dir: Path) -> Path:
        os.kill(os.getpid(), signal.SIGINT)  # a second signal, while the run saves
        return save(model, run_dir)

    handlers = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    cfg = TrainConfig.load(tiny_config(tmp_path, total_steps=100_000))
    with mock.patch.object(sac, "_save_checkpoint", save_interrupted):
        run = train(cfg, progress_bar=False, callbacks=[Terminate()])
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers
    err = capfd.readouterr().err
    assert "SIGTERM: stopping after this step" in err and "SIGINT: still saving" in err
    meta = json.loads((run / "meta.json").read_text())
    assert meta["stopped_by"] == "SIGTERM" and meta["num_timesteps"] == 61
    assert SAC.load(meta["resume_from"]).num_timesteps == 61
    assert SAC.load(run / "model.zip").num_timesteps == 61
    assert not list(run.rglob("*.partial"))


def test_an_interrupted_write_leaves_the_old_file(tmp_path: Path) -> None:
    from lim2n.policies.sac import _replacing

    path = tmp_path / "meta.json"
    path.write_text("old")
    with pytest.raises(KeyboardInterrupt), _replacing(path) as fh:
        fh.write(b"half")
        raise KeyboardInterrupt
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["meta.json"]


def test_total_steps_zero_is_one_line_without_a_traceback() -> None:
    proc = subprocess.run(
        [sys.executable, str(TRAIN), "--total-steps", "0"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert_one_line_error(proc.returncode, proc.stderr, "--total-steps", "0 is out of range")


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--total-steps", "-3"], ["--total-steps", ">= 1"]),
        (["--n-envs", "0"], ["--n-envs", ">= 1"]),
        (["--seed", "seed"], ["--seed", "not an integer"]),
        (["--config", "nope.yaml"], ["nope.yaml", "no such"]),
        (["--config", "README.md"], ["README.md", "not valid YAML"]),
        (["--config", "configs"], ["configs", "not a regular file"]),
        (["--resume", "runs/none/model.zip"], ["--resume runs/none/model.zip", "no such"]),
        (["--resume", "README.md"], ["--resume README.md", "not an SB3 model .zip"]),
        (["--map", "nowhere"], ["nowhere"]),
        (["--bogus"], ["unrecognized arguments: --bogus"]),
        (["--set", "nokey"], ["--set", "'nokey' is not KEY=VALUE", "env.pedestrians.count=2"]),
        (["--set", "sac.algoo=sbx"], ["--set", "unknown key sac.algoo"]),
        (["--set", "sac.algo=sbxx"], ["--set", "sac.algo must be 'sb3' or 'sbx'"]),
        (["--set", "reward.discomfort=-2"], ["--set", "env settings go under env.: env.reward"]),
    ],
)
def test_bad_arguments_are_refused_in_one_line_before_training(
    argv: list[str], words: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)
    with no_training() as seen:
        code, out, err = run_main(argv)
    assert_one_line_error(code, err, *words)
    assert not seen and not out


def test_a_checkpoint_outside_a_run_folder_is_refused(tmp_path: Path) -> None:
    model = tmp_path / "model.zip"
    model.write_bytes((ROOT / "models" / "sac_lim2n.zip").read_bytes())
    with no_training() as seen:
        code, _, err = run_main(["--resume", str(model)])
    assert_one_line_error(code, err, f"{tmp_path} is not a run folder", "init_from")
    assert not seen


def test_bad_config_values_name_the_key(tmp_path: Path) -> None:
    cases = {
        "total_steps: 0\n": r"total_steps: 0(\.0)? is out of range; it must be >= 1",
        "seed: -1\n": r"seed: -1(\.0)? is out of range",
        "sac: {net_arch: [0]}\n": r"sac\.net_arch: 0(\.0)? is out of range",
        "sac: {gamma: 1.5}\n": r"sac\.gamma: 1\.5 is out of range",
        "sac: {ent_coef: lots}\n": r"sac\.ent_coef must be 'auto'",
        f"n_envs: {10**400}\n": r"n_envs: a 1329-bit integer is too large",
        "sac: {extractor: cnn1d}\nenv: {observation: {flatten: true}}\n": r"cnn1d needs",
    }
    for text, pattern in cases.items():
        path = tmp_path / "bad.yaml"
        path.write_text(text)
        with pytest.raises(ConfigError, match=r"bad\.yaml") as info:
            TrainConfig.load(path)
        assert re.search(pattern, str(info.value)), info.value
        with no_training() as seen:
            code, _, err = run_main(["--config", str(path)])
        assert_one_line_error(code, err, "bad.yaml")
        assert re.search(pattern, err) and not seen
    with pytest.raises(ConfigError, match=r"total_steps: 0(\.0)? is out of range"):
        TrainConfig(total_steps=0)  # built directly, checked as strictly
    with pytest.raises(ConfigError, match=r"sac\.batch_size"):
        replace(TrainConfig().sac, batch_size=0)


@given(
    option=st.sampled_from(["--total-steps", "--n-envs", "--seed"]),
    value=st.one_of(
        st.integers(min_value=-(10**25), max_value=10**25).map(str),
        st.integers(min_value=0, max_value=300).map(str),
        st.text(max_size=12),
    ),
)
def test_any_count_argument_is_taken_or_refused_in_one_line(option: str, value: str) -> None:
    key = option[2:].replace("-", "_")
    with no_training() as seen:
        code, _, err = run_main(["--config", str(ROOT / "configs" / "sac.yaml"), option, value])
    if code == 0:
        (cfg,) = seen
        assert getattr(cfg, key) == int(value)
    else:
        assert_one_line_error(code, err, option)
        assert not seen


def test_set_changes_any_key_of_the_run_config(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    args = script.build_parser().parse_args(
        ["--set", "sac.algo=sbx", "--set", "env.pedestrians.count_max=6"]
    )
    cfg, base = script._configs(args)
    assert cfg.sac.algo == "sbx" and cfg.env.pedestrians.count_max == 6
    assert base.sac.algo == "sb3", "the file's config is as written"
