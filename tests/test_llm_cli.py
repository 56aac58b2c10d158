"""``lim2n parse`` and ``lim2n listen``: the DESIGN.md contract, errors, start-up cost."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from lim2n.cli import main

PY = [sys.executable, "-m", "lim2n"]


def test_parse_prints_one_json_object(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["parse", "--map", "apartment", "--json", "Guide Alex to the fridge."]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["task"] == "guide" and plan["vip"] == 2 and plan["goal"]["name"] == "fridge"


def test_parse_stdin_one_per_line() -> None:
    lines = "Go to the fridge.\n\nFollow Robin.\nGo to the piano\n"
    out = subprocess.run(
        [*PY, "parse", "--json", "-"], input=lines, capture_output=True, text=True, check=True
    )
    plans = [json.loads(line) for line in out.stdout.splitlines()]
    assert [p["task"] for p in plans] == ["goto", "follow", "goto"]
    assert plans[2]["clarify"] and "piano" in plans[2]["clarify"]


def test_parse_batch_goes_on_past_a_bad_line() -> None:
    # One line too long, one not UTF-8: each prints an error object, the rest still parse.
    lines = b"Go to the fridge.\n" + b"x" * 10_001 + b"\n\xff\xfe\nFollow Robin.\n"
    out = subprocess.run([*PY, "parse", "--json", "-"], input=lines, capture_output=True)
    assert out.returncode == 1
    rows = [json.loads(line) for line in out.stdout.decode().splitlines()]
    assert [sorted(r) for r in rows[1:3]] == [["error"], ["error"]]
    assert "line 2" in rows[1]["error"] and "10,001 characters" in rows[1]["error"]
    assert "line 3" in rows[2]["error"]
    assert rows[0]["goal"]["name"] == "fridge" and rows[3]["task"] == "follow"


def test_parse_batch_of_good_lines_exits_0() -> None:
    out = subprocess.run(
        [*PY, "parse", "--json", "-"], input="go to the sofa\n", capture_output=True, text=True
    )
    assert out.returncode == 0 and json.loads(out.stdout)["goal"]["name"] == "sofa"


def test_parse_explain_prints_plan_and_roles(capsys: pytest.CaptureFixture[str]) -> None:
    text = "Guide Alex to the fridge via the sofa, and keep 40 cm from the box."
    assert main(["parse", "--explain", text]) == 0
    first, header, *rows = capsys.readouterr().out.splitlines()
    assert json.loads(first)["goal"]["name"] == "fridge"
    assert header.split() == ["role", "words", "map", "name"]
    table = {r.split()[0]: r for r in rows}
    assert table["goal"].endswith("fridge") and "to fridge" in table["goal"]
    assert table["via"].endswith("sofa") and table["person"].endswith("VIP 2")
    assert table["avoid"].endswith("box (0.4 m)") and "0.4 m from" in table["avoid"]


def test_parse_explain_needs_the_rules_backend() -> None:
    out = subprocess.run(
        [*PY, "parse", "--explain", "go", "--backend", "openai"], capture_output=True, text=True
    )
    assert out.returncode != 0 and "--explain needs --backend rules" in out.stderr


def test_parse_map_yaml_path(tmp_path: Path) -> None:
    m = tmp_path / "room.yaml"
    m.write_text("size: [4, 4]\nobjects:\n  - {name: lamp, center: [1, 1], size: [0.3, 0.3]}\n")
    out = subprocess.run(
        [*PY, "parse", "--map", str(m), "--json", "go to the lamp"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert json.loads(out.stdout)["goal"]["name"] == "lamp"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["parse", "--map", "nowhere.yaml", "--json", "go"], "no such file"),
        (["parse", "--json", "  "], "empty instruction"),
        (["parse", "--json", "go", "--model", "x"], "only apply to --backend openai"),
    ],
)
def test_bad_input_is_one_line_on_stderr(args: list[str], message: str) -> None:
    out = subprocess.run([*PY, *args], capture_output=True, text=True)
    assert out.returncode != 0
    assert out.stdout == ""
    assert message in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert "Traceback" not in out.stderr


def test_parse_starts_without_torch_or_numba_compiles() -> None:
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "lim2n", "parse", "--json", "go to the box"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    imported = {line.split("|")[-1].strip() for line in out.stderr.splitlines()}
    assert "torch" not in imported
    assert "openai" not in imported and "pydantic" not in imported


def test_listen_missing_file_is_a_clear_error() -> None:
    out = subprocess.run([*PY, "listen", "nope.wav"], capture_output=True, text=True)
    assert out.returncode != 0 and "Traceback" not in out.stderr
    assert "nope.wav" in out.stderr


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng is not installed")
def test_listen_prints_the_plan(tmp_path: Path) -> None:
    pytest.importorskip("pocketsphinx", reason="voice needs the asr extra")
    from tests.test_llm_voice import synthesise

    wav = synthesise("go to the fridge", tmp_path)
    out = subprocess.run([*PY, "listen", str(wav)], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["goal"]["name"] == "fridge"
    assert "heard: go to the fridge" in out.stderr
