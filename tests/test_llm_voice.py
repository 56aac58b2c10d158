"""Voice: WAVs synthesised by espeak-ng (16 kHz via sox) → pocketsphinx → plan."""

from __future__ import annotations

import shutil
import subprocess
import wave
from pathlib import Path

import numpy as np
import pytest

from lim2n.llm import parse_instruction, transcribe
from lim2n.llm.semantic_map import SemanticMap

needs_tools = pytest.mark.skipif(
    shutil.which("espeak-ng") is None or shutil.which("sox") is None,
    reason="espeak-ng and sox are needed to synthesise speech (apt-get install espeak-ng sox)",
)


def synthesise(text: str, folder: Path) -> Path:
    """``text`` spoken by espeak-ng, as a 16 kHz mono 16-bit WAV."""
    raw = folder / "raw.wav"
    out = folder / (text.replace(" ", "_")[:40] + ".wav")
    subprocess.run(["espeak-ng", "-w", str(raw), text], check=True)
    subprocess.run(["sox", str(raw), "-r", "16000", "-c", "1", "-b", "16", str(out)], check=True)
    return out


@needs_tools
@pytest.mark.parametrize(
    ("said", "task", "vip", "goal", "constraints"),
    [
        ("go to the fridge", "goto", None, "fridge", []),
        ("follow robin", "follow", 1, None, []),
        ("guide alex to the sofa", "guide", 2, "sofa", []),
        ("go to the box and avoid the rug", "goto", None, "box", ["carpet"]),
    ],
)
def test_voice_round_trip(
    tmp_path: Path, said: str, task: str, vip: int | None, goal: str | None, constraints: list[str]
) -> None:
    pytest.importorskip("pocketsphinx", reason="voice needs the asr extra")
    heard = transcribe(synthesise(said, tmp_path), "apartment")
    plan = parse_instruction(heard, "apartment")
    assert plan["clarify"] is None, heard
    assert (plan["task"], plan["vip"], plan["goal"]["name"]) == (task, vip, goal), heard
    assert [c["name"] for c in plan["constraints"]] == constraints, heard


def test_grammar_holds_map_names_and_commands() -> None:
    pytest.importorskip("pocketsphinx", reason="voice needs the asr extra")
    from lim2n.llm.asr import grammar

    text = grammar(SemanticMap.load("apartment"))
    assert text.startswith("#JSGF V1.0;")
    for word in ("fridge", "refrigerator", "glass cabinet", "robin", "alex", "vip", "follow"):
        assert word in text
    assert "tv_stand" not in text  # names are spoken with spaces


def test_wav_is_mixed_down_and_resampled(tmp_path: Path) -> None:
    from lim2n.llm.asr import read_wav

    p = tmp_path / "stereo8k.wav"
    tone = (np.sin(np.arange(8000) / 5) * 1000).astype("<i2")
    with wave.open(str(p), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(np.repeat(tone, 2).tobytes())
    assert len(read_wav(p)) == 2 * 16000  # one second at 16 kHz, 16-bit mono


def test_bad_wav_is_a_clear_error(tmp_path: Path) -> None:
    from lim2n.llm.asr import read_wav

    p = tmp_path / "text.wav"
    p.write_text("not audio")
    with pytest.raises(ValueError, match="not a PCM WAV"):
        read_wav(p)


def test_wav_with_an_odd_rate_or_too_long_is_an_input_error(tmp_path: Path) -> None:
    import wave

    from lim2n.errors import InputError
    from lim2n.llm.asr import AudioError, read_wav

    odd = tmp_path / "odd.wav"
    with wave.open(str(odd), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(100)
        w.writeframes(b"\0\0" * 10)
    with pytest.raises(AudioError, match=r"odd\.wav: a sample rate of 100 Hz"):
        read_wav(odd)
    long = tmp_path / "long.wav"
    with wave.open(str(long), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(b"\0\0" * 8000 * 121)
    with pytest.raises(InputError, match=r"long\.wav: 121 s of audio, more than the 120 s"):
        read_wav(long)
    with pytest.raises(InputError, match="no such file"):
        read_wav(tmp_path / "none.wav")
