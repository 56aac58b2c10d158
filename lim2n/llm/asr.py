"""Offline speech-to-text for instructions: pocketsphinx with a grammar from the map.

The grammar (JSGF) is generated from the command language (go to / follow / guide /
via / avoid, distances, VIP numbers) and the map's object names, aliases and people, so
"guide vip five to the fridge" is recognised as words the parser knows. Speech outside
the grammar falls back to pocketsphinx's open English language model. Words missing from
the pronunciation dictionary (made-up object names) are left out of the grammar.
"""

from __future__ import annotations

import tempfile
import wave
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from lim2n.errors import InputError
from lim2n.llm.semantic_map import SemanticMap

SAMPLE_RATE = 16000

_NUMBERS = [
    "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    "eleven", "twelve", "twenty", "thirty", "forty", "fifty",
]  # fmt: skip
_COMMAND_RULES = """\
public <command> = [<polite>] <clause> ( [<conj>] <clause> ) * ;
<polite> = please | robot | can you | could you | would you | please can you ;
<conj> = and | then | and then | but | while | and also ;
<clause> = <goto> | <follow> | <guide> | <via> | <avoid> ;
<goto> = ( go | head | navigate | drive | move | walk | get ) to <place>
       | take me to <place> | bring me to <place> ;
<follow> = ( follow | accompany | stay behind ) <person> ;
<guide> = ( guide | lead | escort | take | bring ) <person> to <place> ;
<via> = ( via | passing by | pass by | by way of | stop at | going past | through ) <place>
        [ first ] ;
<avoid> = ( avoid | keep away from | keep clear of | stay away from | stay off | steer clear of
          | don't step on | don't walk on | do not step on | don't touch
          | keep <dist> away from | keep <dist> from | stay <dist> away from ) <place> ;
<dist> = half a meter | a meter | <number> ( meters | meter | centimeters )
       | <number> point <number> meters ;
<number> = {numbers} ;
"""


@lru_cache(maxsize=1)
def _dictionary_words() -> frozenset[str]:
    ps = _pocketsphinx()
    path = Path(ps.get_model_path()) / "en-us" / "cmudict-en-us.dict"
    words = set()
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            word = line.split(" ", 1)[0]
            words.add(word.split("(", 1)[0])
    return frozenset(words)


def _pocketsphinx() -> Any:
    try:
        import pocketsphinx
    except ImportError as exc:
        raise ImportError(
            "speech recognition needs pocketsphinx: pip install 'lim2n[asr]'"
        ) from exc
    return pocketsphinx


def grammar(smap: SemanticMap) -> str:
    """The JSGF grammar for instructions on this map."""
    known = _dictionary_words()

    def sayable(phrase: str) -> str | None:
        words = phrase.lower().replace("_", " ").replace("-", " ").split()
        return " ".join(words) if words and all(w in known for w in words) else None

    m = smap.static_map
    names = [(o.name, *o.aliases) for o in m.objects] + [(r.name, *r.aliases) for r in m.regions]
    places = sorted({p for phrases in names for p in map(sayable, phrases) if p is not None})
    people = sorted({p for p in (sayable(x.name) for x in smap.people) if p is not None})
    if not places:
        raise ValueError(
            f"map {smap.name!r}: no object or region name can be spoken (none in the dictionary)"
        )
    person = ["( vip | person | number ) <number>", *people]
    body = _COMMAND_RULES.replace("{numbers}", " | ".join(_NUMBERS))
    return (
        "#JSGF V1.0;\ngrammar lim2n;\n"
        + body
        + f"<place> = [ the ] ( {' | '.join(places)} ) ;\n"
        + f"<person> = {' | '.join(person)} ;\n"
    )


class AudioError(InputError):
    """A recording that cannot be transcribed (missing, not a 16-bit PCM WAV, an odd sample
    rate, too long); the message names the file and says what would be accepted."""


MAX_SECONDS = 120.0
"""Longest recording read, in seconds (an instruction is a few)."""


def read_wav(path: str | Path) -> bytes:
    """16 kHz mono 16-bit PCM bytes of a WAV file (mixed down and resampled if needed)."""
    p = Path(path)
    if not p.is_file():
        raise AudioError(f"{p}: no such file")
    try:
        with wave.open(str(p), "rb") as wav:
            channels, width, rate = wav.getnchannels(), wav.getsampwidth(), wav.getframerate()
            if not 4000 <= rate <= 192_000:
                raise AudioError(
                    f"{p}: a sample rate of {rate} Hz; record at 8 to 48 kHz (16 kHz is best)"
                )
            if wav.getnframes() > MAX_SECONDS * rate:
                raise AudioError(
                    f"{p}: {wav.getnframes() / rate:.0f} s of audio, more than the "
                    f"{MAX_SECONDS:g} s a recording may have; say the instruction alone"
                )
            frames = wav.readframes(wav.getnframes())
    except (wave.Error, EOFError) as exc:
        raise AudioError(f"{p}: not a PCM WAV file ({exc})") from exc
    if width != 2:
        raise AudioError(
            f"{p}: {8 * width}-bit samples; convert to 16-bit, e.g. "
            f"`sox {p.name} -r 16000 -c 1 -b 16 out.wav`"
        )
    if len(frames) % (2 * channels):
        frames = frames[: len(frames) - len(frames) % (2 * channels)]  # a cut-off last frame
    audio = np.frombuffer(frames, dtype="<i2").astype(np.float64)
    if channels > 1:
        audio = audio.reshape(-1, channels).mean(axis=1)
    if rate != SAMPLE_RATE and audio.size:
        # Linear interpolation is enough for speech going into a 16 kHz recogniser.
        n = int(round(audio.size * SAMPLE_RATE / rate))
        audio = np.interp(np.linspace(0, audio.size - 1, n), np.arange(audio.size), audio)
    return np.clip(np.round(audio), -32768, 32767).astype("<i2").tobytes()


def _decode(data: bytes, **config: Any) -> str:
    ps = _pocketsphinx()
    decoder = ps.Decoder(samprate=SAMPLE_RATE, loglevel="FATAL", **config)
    decoder.start_utt()
    decoder.process_raw(data, full_utt=True)
    decoder.end_utt()
    hyp = decoder.hyp()
    return "" if hyp is None else str(hyp.hypstr).strip()


def transcribe(wav_path: str | Path, smap: SemanticMap, grammar: bool = True) -> str:
    """The words spoken in ``wav_path``: with the map's grammar first, else the open model."""
    # Silence around the speech: a recording cut right after the last word otherwise loses
    # that word (the decoder never sees the utterance end).
    pad = bytes(2 * SAMPLE_RATE // 4)
    data = pad + read_wav(wav_path) + pad
    if grammar:
        with tempfile.TemporaryDirectory() as tmp:
            gram = Path(tmp) / "lim2n.gram"
            gram.write_text(_grammar_text(smap), encoding="utf-8")
            text = _decode(data, jsgf=str(gram))
        if text:
            return text
    return _decode(data)


def _grammar_text(smap: SemanticMap) -> str:
    return grammar(smap)
