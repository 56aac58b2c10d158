"""The one policy registry: names and model files to policies, for every entry point."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lim2n  # noqa: F401
from lim2n.policies.registry import NAMES, PolicyRef, load_policy

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "sac_lim2n.zip"


@pytest.mark.parametrize("name", NAMES)
def test_every_builtin_drives_nav_v0(name: str) -> None:
    env = gym.make("lim2n/Nav-v0")
    obs, _ = env.reset(seed=3)
    act = load_policy(name, env)
    for _ in range(5):
        action = act(obs)
        assert env.action_space.contains(np.asarray(action, dtype=np.float32))
        obs, *_ = env.step(action)


def test_a_model_comes_with_its_run_config_and_acts_deterministically() -> None:
    ref = PolicyRef(str(MODEL))
    assert ref.is_model and ref.label == "SAC policy sac_lim2n.zip"
    cfg = ref.env_config()
    assert cfg is not None and "path" in cfg.observation.types
    env = gym.make("lim2n/Nav-v0", config=cfg)
    obs, _ = env.reset(seed=0)
    a, b = ref.make(env), load_policy(MODEL, env)
    assert np.array_equal(a(obs), b(obs))


@pytest.mark.parametrize("name", ["sac", "models/none.zip", str(ROOT / "README.md")])
def test_unknown_policies_say_what_is_accepted(name: str) -> None:
    with pytest.raises(ValueError, match="'planner', 'gap', 'random' or an existing SB3"):
        PolicyRef(name)


def test_a_zip_that_is_no_sb3_model_is_refused_by_name(tmp_path: Path) -> None:
    import zipfile

    from lim2n.errors import InputError

    fake = tmp_path / "model.zip"
    with zipfile.ZipFile(fake, "w") as archive:
        archive.writestr("notes.txt", "not a model")
    with pytest.raises(InputError, match=r"policy .*model\.zip: not an SB3 model \.zip \(no data"):
        PolicyRef(str(fake))
    fake.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(InputError, match=r"not an SB3 model \.zip"):
        PolicyRef(str(fake))


def test_builtins_need_no_run_config() -> None:
    assert all(PolicyRef(n).env_config() is None and not PolicyRef(n).is_model for n in NAMES)


def test_evaluate_py_takes_the_planner() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "evaluate.py"), "--policy", "planner", "--episodes", "2"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["policy"] == "planner" and result["episodes"] == 2
    assert 0.0 <= result["success_rate"] <= 1.0


def test_evaluate_py_refuses_an_unknown_policy_with_a_message() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "evaluate.py"), "--policy", "sac"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "use 'planner', 'gap', 'random'" in proc.stderr
