"""The package: light import, registration, the CLI demo and the config module."""

import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from PIL import Image

from lim2n.cli import main
from lim2n.config import ConfigError, from_dict


def test_import_is_light_and_registers() -> None:
    code = (
        "import sys, lim2n, gymnasium as gym\n"
        "assert 'lim2n/Nav-v0' in gym.registry\n"
        "heavy = [m for m in ('torch', 'numba', 'stable_baselines3', 'cv2') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_demo_writes_a_gif(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo.gif"
    assert main(["demo", "--out", str(out), "--seed", "1", "--max-steps", "40"]) == 0
    with Image.open(out) as gif:
        assert gif.n_frames > 10
        assert gif.size == (500, 400)
    assert "wrote" in capsys.readouterr().out


def test_demo_bad_output_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--out", "demo.mp4"]) == 2
    assert "must end in .gif or .png" in capsys.readouterr().err


@dataclass(frozen=True)
class Inner:
    speed: float = 1.0
    names: tuple[str, ...] = ()


@dataclass(frozen=True)
class Outer:
    steps: int = 3
    mode: str | None = None
    inner: Inner = field(default_factory=Inner)


def test_from_dict_converts_and_rejects() -> None:
    cfg = from_dict(Outer, {"steps": 5, "inner": {"speed": 2, "names": ["a", "b"]}})
    assert cfg == Outer(5, None, Inner(2.0, ("a", "b")))
    with pytest.raises(
        ConfigError, match=r"unknown key inner\.sped .*expected one of: names, speed"
    ):
        from_dict(Outer, {"inner": {"sped": 1}})
    with pytest.raises(ConfigError, match=r"steps: expected an integer, got 2\.5"):
        from_dict(Outer, {"steps": 2.5})
    with pytest.raises(ConfigError, match="steps: expected an integer, got True"):
        from_dict(Outer, {"steps": True})
    with pytest.raises(ConfigError, match=r"inner\.names\[1\]: expected a string"):
        from_dict(Outer, {"inner": {"names": ["a", 3]}})


def test_demo_takes_any_registered_policy(tmp_path: Path) -> None:
    out = tmp_path / "demo.png"
    assert main(["demo", "--out", str(out), "--policy", "planner", "--max-steps", "20"]) == 0
    assert out.is_file()
