"""One ``--map`` everywhere: train.py, evaluate.py and every ``lim2n`` command.

Each takes a built-in name, a lim2n map YAML or a Nav2 map YAML, loaded by StaticMap.load.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from lim2n.cli import build_parser, map_reference
from lim2n.envs.static_map import MapError, StaticMap

ROOT = Path(__file__).resolve().parents[1]
FLAT = ROOT / "tests" / "data" / "nav2" / "flat.yaml"
NAMED = ROOT / "tests" / "data" / "nav2" / "flat_named.yaml"


def test_map_reference_keeps_names_and_makes_files_absolute(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert map_reference("apartment") == "apartment"
    monkeypatch.chdir(FLAT.parent)
    assert map_reference("flat.yaml") == str(FLAT)
    assert StaticMap.load(map_reference("flat_named.yaml")).name == "nav2_flat"
    with pytest.raises(MapError, match="no such file and no built-in map"):
        map_reference(str(tmp_path / "nope.yaml"))


@pytest.mark.parametrize(
    "argv",
    [
        ["parse", "--json", "x"],
        ["listen", "a.wav"],
        ["sketch", "--json", "s.json"],
        ["plan"],
        ["ui"],
        ["replay", "bag", "--model", "m.zip"],
    ],
)
def test_every_command_takes_map(argv: list[str]) -> None:
    assert build_parser().parse_args([*argv, "--map", str(FLAT)]).map == str(FLAT)


def load_script(name: str) -> Any:
    spec = importlib.util.spec_from_file_location(f"_{name}_script", ROOT / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_train_py_map_sets_the_env_world_map(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    script = load_script("train")
    seen: dict[str, Any] = {}

    def fake_train(cfg: Any, **_: Any) -> Path:
        seen["cfg"] = cfg
        return Path("runs/fake")

    monkeypatch.setattr(script, "train", fake_train)
    config = str(ROOT / "configs" / "sac_path.yaml")
    monkeypatch.setattr(sys, "argv", ["train.py", "--config", config, "--map", str(NAMED)])
    assert script.main() == 0
    assert seen["cfg"].env.world.map == str(NAMED)
    monkeypatch.setattr(sys, "argv", ["train.py", "--config", config, "--map", "nope.yaml"])
    assert script.main() == 2
    assert "nope.yaml" in capsys.readouterr().err


def run_evaluate(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(ROOT / "evaluate.py"), *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_evaluate_py_map_runs_the_policy_on_that_map() -> None:
    proc = run_evaluate("--policy", "planner", "--episodes", "2", "--map", str(FLAT))
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["episodes"] == 2 and 0.0 <= result["success_rate"] <= 1.0


def test_evaluate_py_map_errors() -> None:
    proc = run_evaluate("--map", str(FLAT))
    assert proc.returncode == 2 and "has no benchmark tests" in proc.stderr
    assert f"evaluate.py --policy POLICY --map {FLAT}" in proc.stderr
    proc = run_evaluate("--policy", "planner", "--map", "nope.yaml")
    assert proc.returncode == 2 and "nope.yaml" in proc.stderr
